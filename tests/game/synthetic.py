"""The game tests' character provider (game.avatar_view.DemoProvider)."""

from game.avatar_view import DemoProvider as SyntheticProvider

__all__ = ["SyntheticProvider"]
