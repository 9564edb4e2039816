"""The meter/scoring controller of the camera modes: how the avatar's features are measured,
how a photo is scored against the avatar on screen, and "hold a match" in Mirror."""

from __future__ import annotations

import logging

log = logging.getLogger(__name__)

HOLD_S = 1.0  # mirror: hold a match this long to celebrate
# The match and the stars are scores that given fractions of real same-emotion pairs reach
# (the fitted score distribution: labelled photos against the preset of their own emotion,
# out of fold; analysis.fitted.ScoreDistribution). Without a fitted model: these scores.
MATCH_FRACTION = 2 / 3  # two thirds of real same-emotion pairs reach the match
STAR_FRACTIONS = (0.9, MATCH_FRACTION, 1 / 3)  # one star, two stars (the match), three stars
UNFITTED_MATCH = 60.0
UNFITTED_STARS = (40.0, 60.0, 80.0)
HOLD_DECAY = 2.0  # below the match, the held time drains at this rate (not reset at once)


def avatar_features(character, presets: dict):
    """The analysis layer's AvatarFeatures of ``character`` (its range from ``presets``), or
    None when the character cannot be measured."""
    from analysis.avatar import AvatarFeatures

    try:
        return AvatarFeatures(character, presets)
    except (ValueError, KeyError, IndexError) as exc:
        log.warning("%s cannot be measured (%s)", character.id, exc)
        return None


def preset_poses(app) -> dict:
    """Every preset pose of the app's content by name ({} without content)."""
    try:
        return {n: app.provider.preset(n) for n in app.provider.presets()}
    except Exception as exc:  # no content: nothing to compare with
        log.info("no presets: %s", exc)
        return {}


def fitted_model():
    """The analysis layer's fitted scoring (analysis.fitted.load_model), None without one."""
    try:
        from analysis.fitted import load_model

        return load_model()
    except (ImportError, ValueError, OSError) as exc:
        log.info("no fitted scoring: %s", exc)
        return None


def score_distribution(geometry: bool = False):
    """The fitted ScoreDistribution (``geometry``: of the geometry alone, the meter of a pose
    against a photo in Mimic), or None without a fitted model."""
    model = fitted_model()
    if model is None:
        return None
    return getattr(model, "geometry_distribution" if geometry else "distribution", None)


def default_match(geometry: bool = False) -> float:
    """The score that counts as a match (without a therapist's choice): what
    :data:`MATCH_FRACTION` of real same-emotion pairs reach."""
    dist = score_distribution(geometry)
    return UNFITTED_MATCH if dist is None else round(dist.threshold_for(MATCH_FRACTION), 1)


def star_thresholds(geometry: bool = False) -> tuple[float, ...]:
    """The meter's stars: the scores :data:`STAR_FRACTIONS` of real same-emotion pairs reach."""
    dist = score_distribution(geometry)
    if dist is None:
        return UNFITTED_STARS
    return tuple(round(dist.threshold_for(f), 1) for f in STAR_FRACTIONS)


def meter_score(face, target, mirrored: bool, posterior=None, emotion=None):
    """The meter's Score of a face's relative features (F,) against a target's (F,): the
    fitted meter (analysis.fitted: the same weights as its score distribution; with the real
    face's own ``posterior`` and the ``emotion`` the other side shows, blended as there),
    else analysis.scoring.compare."""
    model = fitted_model()
    if model is not None:
        return model.score(face, target, mirrored, posterior, emotion)
    from analysis.scoring import compare

    return compare(face, target, mirrored)


def measure_photo(features, photo, joints):
    """The Score of the avatar posed with ``joints`` against ``photo`` (None without a face in
    the photo or a measurable character). The photo is the target: the areas its expression
    moves count most (a neutral avatar is far from a broad smile, even with calm brows)."""
    if features is None or not photo.has_face:
        return None
    avatar = features.relative_joints(joints)
    # the geometry alone: a drawn pose has no posterior, and blending in the photo's posterior
    # of the pose's nearest emotion would jump as that flips (its threshold and stars come
    # from the geometry's own fitted distribution: default_match(geometry=True))
    return meter_score(avatar, photo.relative, photo.mirrored)


def _posterior(photo):
    return getattr(photo.result, "posterior", None)


def closest_emotion(photo, features, presets: dict) -> str | None:
    """The preset pose whose avatar features are closest to the photo's (its emotion name)."""
    if features is None or not photo.has_face or not presets:
        return None
    best, best_s = None, -1.0
    for name, pose in presets.items():
        try:
            s = meter_score(photo.relative, features.target(pose).relative, photo.mirrored,
                            _posterior(photo), name).overall  # fmt: skip
        except (ValueError, KeyError) as exc:
            log.info("preset %s not compared: %s", name, exc)
            continue
        if s > best_s:
            best, best_s = name, s
    return best


class HoldMatch:
    """Mirror's "hold a match for a second": ``update(dt, overall, face_ok)`` is True while the
    score has stayed at or above ``threshold`` for ``hold_s``. A brief dip below the threshold
    drains the held time at ``decay`` times the rate (a camera wobble is forgiven); losing the
    face resets it."""

    def __init__(self, threshold: float, hold_s: float = HOLD_S, decay: float = HOLD_DECAY):
        self.threshold = float(threshold)
        self.hold_s = hold_s
        self.decay = decay
        self.held = 0.0

    def reset(self) -> None:
        self.held = 0.0

    def good(self, overall: float | None, face_ok: bool) -> bool:
        return face_ok and overall is not None and overall >= self.threshold

    def update(self, dt: float, overall: float | None, face_ok: bool) -> bool:
        if self.good(overall, face_ok):
            self.held += dt
        elif face_ok:
            self.held = max(0.0, self.held - self.decay * dt)
        else:
            self.held = 0.0
        return self.good(overall, face_ok) and self.held >= self.hold_s

    @property
    def progress(self) -> float:
        return min(1.0, self.held / self.hold_s) if self.hold_s > 0 else 1.0
