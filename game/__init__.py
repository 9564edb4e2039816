"""buildaface game layer: pygame-ce scenes, input, kiosk, session storage, command line."""

__version__ = "0.1.0"
