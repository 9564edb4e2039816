"""Widgets drawn in code: buttons with code-drawn icons, sliders, the PIN pad, the timeline."""
