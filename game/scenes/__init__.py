"""Scenes, one per file. ``base.UIScene`` is the shared base (background, widget group)."""
