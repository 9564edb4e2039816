"""Scenes, one per file. ``base.UIScene`` is the shared base (background, widget group)."""

from game.app import register_route  # noqa: E402


def _register() -> None:
    """The screens the App opens by name (game.app.ROUTES): it never imports scene classes."""

    def start(app):
        from game.scenes.start import StartScene

        return StartScene(app)

    def attract(app):
        from game.scenes.attract import AttractScene

        return AttractScene(app)

    def pin_pad(app):
        from game.scenes.pin_pad import PinPadScene

        return PinPadScene(app)

    def grownups(app):
        from game.scenes.grownups import GrownUpsScene

        return GrownUpsScene(app)

    for name, factory in (
        ("start", start),
        ("attract", attract),
        ("pin_pad", pin_pad),
        ("grownups", grownups),
    ):
        register_route(name, factory)


_register()
