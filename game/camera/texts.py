"""The words a camera mode says: kind texts for camera and face states, and every hint of
analysis.scoring as a translatable literal."""

from __future__ import annotations

from game.i18n import N_, _

# Kind texts (English source, translated where drawn). Keys are analysis.SourceState /
# analysis.Gate values, so this module does not need the analysis layer to import.
CAMERA_TEXT = {
    "starting": N_("Starting the camera..."),
    "no camera": N_("I can't find a camera. You can play with a photo!"),
    "camera busy": N_("The camera is busy with another program."),
    "camera lost": N_("The camera went away. Plug it back in and we carry on."),
    "ended": N_("The camera went away. Plug it back in and we carry on."),
    "closed": N_("The camera is off."),
    "camera trouble": N_("Something went wrong with the camera. Go back and try again."),
}
FACE_TEXT = {
    "no face": N_("I can't see you. Come in front of the camera!"),
    "look at the camera": N_("Look at the camera"),
}
# a user's landmark model unsure of the points (analysis Gate.UNCLEAR): the no-face sentence
FACE_TEXT["unclear face"] = FACE_TEXT["no face"]


def camera_message(state) -> str:
    """The kind text for a SourceState ("" when the camera is fine)."""
    value = getattr(state, "value", state)
    text = CAMERA_TEXT.get(value)
    return _(text) if text else ""


def face_message(gate) -> str:
    value = getattr(gate, "value", gate)
    text = FACE_TEXT.get(value)
    return _(text) if text else ""


# Every hint sentence of analysis.scoring, as extractable literals (the child's own sides
# spelled out, so a translation can agree in gender). (feature, direction, gentle, side).
HINT_TEXTS = {
    ("eye_open", 1, False, None): N_("Open your eyes wide"),
    ("eye_open", 1, True, None): N_("Open your eyes a bit wider"),
    ("eye_open", 1, False, "left"): N_("Open your left eye wide"),
    ("eye_open", 1, True, "left"): N_("Open your left eye a bit wider"),
    ("eye_open", 1, False, "right"): N_("Open your right eye wide"),
    ("eye_open", 1, True, "right"): N_("Open your right eye a bit wider"),
    ("eye_open", -1, False, None): N_("Close your eyes"),
    ("eye_open", -1, True, None): N_("Close your eyes a little"),
    ("eye_open", -1, False, "left"): N_("Close your left eye"),
    ("eye_open", -1, True, "left"): N_("Close your left eye a little"),
    ("eye_open", -1, False, "right"): N_("Close your right eye"),
    ("eye_open", -1, True, "right"): N_("Close your right eye a little"),
    ("brow_raise", 1, False, None): N_("Raise your eyebrows"),
    ("brow_raise", 1, True, None): N_("Raise your eyebrows a bit more"),
    ("brow_raise", 1, False, "left"): N_("Raise your left eyebrow"),
    ("brow_raise", 1, True, "left"): N_("Raise your left eyebrow a bit more"),
    ("brow_raise", 1, False, "right"): N_("Raise your right eyebrow"),
    ("brow_raise", 1, True, "right"): N_("Raise your right eyebrow a bit more"),
    ("brow_raise", -1, False, None): N_("Lower your eyebrows"),
    ("brow_raise", -1, True, None): N_("Lower your eyebrows a little"),
    ("brow_raise", -1, False, "left"): N_("Lower your left eyebrow"),
    ("brow_raise", -1, True, "left"): N_("Lower your left eyebrow a little"),
    ("brow_raise", -1, False, "right"): N_("Lower your right eyebrow"),
    ("brow_raise", -1, True, "right"): N_("Lower your right eyebrow a little"),
    ("inner_brow_gap", 1, False, None): N_("Relax your eyebrows apart"),
    ("inner_brow_gap", 1, True, None): N_("Relax your eyebrows a little"),
    ("inner_brow_gap", -1, False, None): N_("Pull your eyebrows together"),
    ("inner_brow_gap", -1, True, None): N_("Pull your eyebrows together a little"),
    ("brow_tilt", 1, False, None): N_("Lift the inner ends of your eyebrows"),
    ("brow_tilt", 1, True, None): N_("Lift the inner ends of your eyebrows a little"),
    ("brow_tilt", -1, False, None): N_("Push the inner ends of your eyebrows down"),
    ("brow_tilt", -1, True, None): N_("Push the inner ends of your eyebrows down a little"),
    ("mouth_open", 1, False, None): N_("Open your mouth"),
    ("mouth_open", 1, True, None): N_("Open your mouth a bit more"),
    ("mouth_open", -1, False, None): N_("Close your mouth"),
    ("mouth_open", -1, True, None): N_("Close your mouth a little"),
    ("mouth_width", 1, False, None): N_("Stretch your lips wide"),
    ("mouth_width", 1, True, None): N_("Stretch your lips a bit wider"),
    ("mouth_width", -1, False, None): N_("Make your mouth small"),
    ("mouth_width", -1, True, None): N_("Make your mouth a bit smaller"),
    ("lip_corner_lift", 1, False, None): N_("Smile more"),
    ("lip_corner_lift", 1, True, None): N_("Smile a bit more"),
    ("lip_corner_lift", 1, False, "left"): N_("Lift the left corner of your mouth"),
    ("lip_corner_lift", 1, True, "left"): N_("Lift the left corner of your mouth a little"),
    ("lip_corner_lift", 1, False, "right"): N_("Lift the right corner of your mouth"),
    ("lip_corner_lift", 1, True, "right"): N_("Lift the right corner of your mouth a little"),
    ("lip_corner_lift", -1, False, None): N_("Turn the corners of your mouth down"),
    ("lip_corner_lift", -1, True, None): N_("Turn the corners of your mouth down a little"),
    ("lip_corner_lift", -1, False, "left"): N_("Lower the left corner of your mouth"),
    ("lip_corner_lift", -1, True, "left"): N_("Lower the left corner of your mouth a little"),
    ("lip_corner_lift", -1, False, "right"): N_("Lower the right corner of your mouth"),
    ("lip_corner_lift", -1, True, "right"): N_("Lower the right corner of your mouth a little"),
    ("jaw_drop", 1, False, None): N_("Drop your chin"),
    ("jaw_drop", 1, True, None): N_("Drop your chin a little"),
    ("jaw_drop", -1, False, None): N_("Close your jaw"),
    ("jaw_drop", -1, True, None): N_("Close your jaw a little"),
    ("mouth_roundness", 1, False, None): N_("Make your lips round, like an O"),
    ("mouth_roundness", 1, True, None): N_("Make your lips a bit rounder"),
    ("mouth_roundness", -1, False, None): N_("Relax your lips"),
    ("mouth_roundness", -1, True, None): N_("Relax your lips a little"),
}


def hint_text(hint) -> str:
    """A Score's hint in the child's language. The analysis layer words it in English
    (``hint.text``); the same sentence is looked up here as a translatable literal."""
    if hint is None:
        return ""
    from analysis.scoring import SMALL_CHANGE

    text = HINT_TEXTS.get((hint.feature, hint.direction, hint.amount < SMALL_CHANGE, hint.side))
    return _(text) if text is not None else hint.text


# game.camera.hints' way back towards neutral, said as "relax": (feature, direction, gentle)
RELAX_TEXTS = {
    ("lip_corner_lift", -1, False): N_("Relax your smile"),
    ("lip_corner_lift", -1, True): N_("Relax your smile a little"),
    ("lip_corner_lift", 1, False): N_("Let the corners of your mouth relax"),
    ("lip_corner_lift", 1, True): N_("Let the corners of your mouth relax a little"),
    ("eye_open", -1, False): N_("Relax your eyes"),
    ("eye_open", -1, True): N_("Relax your eyes a little"),
    ("mouth_width", -1, False): N_("Relax your lips"),
    ("mouth_width", -1, True): N_("Relax your lips a little"),
}


def choice_text(hint) -> str:
    """A :class:`game.camera.hints.Hint` in the child's language ("" for None)."""
    if hint is None:
        return ""
    if hint.relax:
        text = RELAX_TEXTS.get((hint.feature, hint.direction, hint.gentle))
    else:
        text = HINT_TEXTS.get((hint.feature, hint.direction, hint.gentle, hint.side))
    return _(text) if text is not None else ""
