"""Plain records of the storage layer (frozen dataclasses; no database code here)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

# The play modes a session can include (game issue + analysis issue).
MODES = ("build", "mimic", "mirror", "become")
# The emotions the presets and the mimic/mirror modes use.
EMOTIONS = ("happy", "sad", "angry", "surprised", "afraid", "disgusted", "neutral")
LANGUAGES = ("en", "pt")
# Attempt states: an attempt is "in_progress" until finished; one found "in_progress" when the
# storage is opened again belonged to a process that died, and becomes "interrupted".
ATTEMPT_STATES = ("in_progress", "done", "abandoned", "interrupted")
# The event kinds that are the thesis' effort measures (Fig. 4.5), counted per attempt.
EFFORT_KINDS = {
    "curves_created": "curve_created",
    "curves_modified": "curve_modified",
    "curves_deleted": "curve_deleted",
    "clicks": "tap",
}


def _filter_known(cls, data: dict[str, Any]) -> dict[str, Any]:
    names = {f.name for f in fields(cls)}
    return {k: v for k, v in data.items() if k in names}


@dataclass(frozen=True)
class ChildSettings:
    """Per-child preferences. ``photo_consent``: photos of this child may be saved (off by
    default: camera frames are otherwise processed in memory only)."""

    photo_consent: bool = False
    sound: bool = True
    music: bool = False

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> ChildSettings:
        data = _filter_known(cls, data or {})
        return cls(**{k: bool(v) for k, v in data.items()})


@dataclass(frozen=True)
class Child:
    id: int
    display_name: str  # a first name or a pseudonym: the game needs nothing more
    avatar: str = ""  # the chosen character id
    language: str | None = None  # None: the installation's language
    settings: ChildSettings = field(default_factory=ChildSettings)
    archived: bool = False
    created_at: float = 0.0


@dataclass(frozen=True)
class Therapist:
    id: int
    name: str
    created_at: float = 0.0


@dataclass(frozen=True)
class SessionConfig:
    """What a therapist picks when starting a session.

    ``difficulty``: the score (0-100) that counts as a match; ``length_min``: the session
    length in minutes; ``idle_timeout_min``: minutes without input before the attract screen."""

    modes: tuple[str, ...] = MODES
    emotions: tuple[str, ...] = ("happy", "sad", "angry", "surprised")
    difficulty: float = 60.0
    length_min: float = 15.0
    idle_timeout_min: float = 3.0
    sound: bool = True
    music: bool = False
    photos_allowed: bool = False

    def __post_init__(self) -> None:
        modes = tuple(self.modes)
        emotions = tuple(self.emotions)
        if not modes or any(m not in MODES for m in modes):
            raise ValueError(f"modes must be a non-empty subset of {MODES}, got {modes}")
        if not emotions or any(e not in EMOTIONS for e in emotions):
            raise ValueError(f"emotions must be a non-empty subset of {EMOTIONS}, got {emotions}")
        if not 0.0 <= float(self.difficulty) <= 100.0:
            raise ValueError(f"difficulty is a score from 0 to 100, got {self.difficulty}")
        if not 1.0 <= float(self.length_min) <= 240.0:
            raise ValueError(f"session length is 1 to 240 minutes, got {self.length_min}")
        if not 0.5 <= float(self.idle_timeout_min) <= 120.0:
            raise ValueError(f"idle timeout is 0.5 to 120 minutes, got {self.idle_timeout_min}")
        object.__setattr__(self, "modes", modes)
        object.__setattr__(self, "emotions", emotions)
        for name in ("difficulty", "length_min", "idle_timeout_min"):
            object.__setattr__(self, name, float(getattr(self, name)))

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["modes"] = list(self.modes)
        d["emotions"] = list(self.emotions)
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> SessionConfig:
        return cls(**_filter_known(cls, data or {}))


@dataclass(frozen=True)
class Session:
    id: int
    child_id: int
    started_at: float
    ended_at: float | None
    config: SessionConfig
    therapist_id: int | None = None
    device: str = ""


@dataclass(frozen=True)
class ScoreSample:
    """One score of an attempt, ``t`` seconds after the attempt started (DESIGN §5 Score)."""

    t: float
    overall: float
    brows: float | None = None
    eyes: float | None = None
    mouth: float | None = None


@dataclass(frozen=True)
class Attempt:
    """One try at one pose: build it (free draw towards an emotion), mimic a picture, or mirror
    with the webcam. ``time_to_success``: seconds from start to the first match (None: no match).
    The effort counts are the thesis' measures (Fig. 4.5)."""

    id: int
    session_id: int
    child_id: int
    mode: str
    emotion: str | None
    target_pose: str | None
    started_at: float
    ended_at: float | None
    status: str
    success: bool = False
    time_to_success: float | None = None
    best_score: float | None = None
    curves_created: int = 0
    curves_modified: int = 0
    curves_deleted: int = 0
    clicks: int = 0

    @property
    def duration(self) -> float | None:
        return None if self.ended_at is None else self.ended_at - self.started_at


@dataclass(frozen=True)
class Event:
    id: int
    t: float
    kind: str
    data: dict[str, Any]
    child_id: int | None = None
    session_id: int | None = None
    attempt_id: int | None = None


@dataclass(frozen=True)
class SavedItem:
    """A saved pose or timeline: ``data`` is its JSON document (buildaface.pose/1 or
    buildaface.timeline/1)."""

    id: int
    child_id: int | None
    name: str
    data: dict[str, Any]
    created_at: float


@dataclass(frozen=True)
class PhotoInfo:
    id: int
    child_id: int
    created_at: float
    size: int  # bytes of the PNG
    note: str = ""


@dataclass(frozen=True)
class ChildFootprint:
    """Everything stored about one child, counted: shown to the therapist before deleting."""

    sessions: int
    attempts: int
    scores: int
    events: int
    poses: int
    timelines: int
    photos: int

    @property
    def total(self) -> int:
        return sum(asdict(self).values())


@dataclass(frozen=True)
class SetAside:
    """A database file that could not be used and was moved out of the way (never deleted)."""

    original: str
    moved_to: str
    reason: str  # "corrupt", "foreign" or "damaged-wal" (a copy of the -wal was kept)
    detail: str
