"""Synthetic pointer helpers for the game tests."""

from __future__ import annotations

from game import input as gi
from game.cli.play import canvas_stroke_points  # noqa: F401  (re-exported for the tests)

DT = 1 / 60


def tap(app, x, y, finger=None):
    if finger is None:
        app.step(DT, [gi.mouse_down(x, y)])
        app.step(DT, [gi.mouse_up(x, y)])
    else:
        app.step(DT, [gi.finger(gi.DOWN, finger, x, y, app.size)])
        app.step(DT, [gi.finger(gi.UP, finger, x, y, app.size)])


def tap_button(app, scene, name):
    b = scene.find_button(name)
    assert b.visible and b.enabled, name
    tap(app, *b.rect.center)


def drag(app, points, finger=None, release=True, button=1):
    if finger is None:
        app.step(DT, [gi.mouse_down(*points[0], button=button)])
        for p in points[1:]:
            app.step(DT, [gi.mouse_move(*p, buttons=(1, 0, 0))])
        if release:
            app.step(DT, [gi.mouse_up(*points[-1], button=button)])
    else:
        app.step(DT, [gi.finger(gi.DOWN, finger, *points[0], app.size)])
        for p in points[1:]:
            app.step(DT, [gi.finger(gi.MOVE, finger, *p, app.size)])
        if release:
            app.step(DT, [gi.finger(gi.UP, finger, *points[-1], app.size)])


def line(p0, p1, n=12):
    return [
        (p0[0] + (p1[0] - p0[0]) * i / (n - 1), p0[1] + (p1[1] - p0[1]) * i / (n - 1))
        for i in range(n)
    ]
