"""The camera modes' tiles on the mode select screen (registered on import, from the end of
game/scenes/mode_select.py)."""

from __future__ import annotations

from game.camera.source import camera_threaded
from game.i18n import N_


def _mimic(app):
    from game.scenes.photo_capture import PhotoCaptureScene

    return PhotoCaptureScene(app, threaded=camera_threaded(app))


def _mirror(app):
    from game.scenes.mirror import MirrorScene

    return MirrorScene(app, threaded=camera_threaded(app))


def register_modes() -> None:
    from game.scenes.mode_select import ModeEntry, register_mode
    from game.widgets import theme

    register_mode(
        ModeEntry(
            "mimic",
            "face",
            N_("Mimic your picture"),
            _mimic,
            color=theme.PEACH_SOFT,
        )
    )
    register_mode(
        ModeEntry(
            "mirror",
            "camera",
            N_("Mirror"),
            _mirror,
            color=theme.ACCENT_SOFT,
        )
    )


register_modes()
