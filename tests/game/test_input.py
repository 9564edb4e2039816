import pygame

from game import input as gi
from game.input import CANCEL, DOWN, MOVE, UP, InputAdapter


def test_mouse_becomes_pointer_events():
    a = InputAdapter((800, 600))
    (down,) = a.translate(gi.mouse_down(10, 20), 1.0)
    assert (down.kind, down.id, down.x, down.y, down.button, down.t) == (
        DOWN,
        "mouse",
        10,
        20,
        1,
        1.0,
    )
    (move,) = a.translate(gi.mouse_move(15, 25), 1.1)
    assert move.kind == MOVE and move.pressed
    (up,) = a.translate(gi.mouse_up(15, 25), 1.2)
    assert up.kind == UP and not up.pressed
    (hover,) = a.translate(gi.mouse_move(30, 30), 1.3)
    assert hover.kind == MOVE and not hover.pressed


def test_fingers_keep_their_own_ids_and_pixels():
    a = InputAdapter((1000, 500))
    (d1,) = a.translate(gi.finger(DOWN, 1, 100, 50, (1000, 500)), 0)
    (d2,) = a.translate(gi.finger(DOWN, 2, 900, 450, (1000, 500)), 0)
    assert d1.id != d2.id and d1.source == "touch"
    assert (round(d1.x), round(d1.y)) == (100, 50)
    assert (round(d2.x), round(d2.y)) == (900, 450)
    (m2,) = a.translate(gi.finger(MOVE, 2, 800, 400, (1000, 500)), 0)
    assert m2.id == d2.id
    (u1,) = a.translate(gi.finger(UP, 1, 100, 50, (1000, 500)), 0)
    assert u1.id == d1.id and u1.kind == UP


def test_touch_synthesized_mouse_and_stray_fingers_are_dropped():
    a = InputAdapter((800, 600))
    ev = pygame.event.Event(pygame.MOUSEBUTTONDOWN, pos=(5, 5), button=1, touch=True)
    assert a.translate(ev, 0) == []
    assert a.translate(gi.finger(MOVE, 7, 10, 10, (800, 600)), 0) == []  # never went down
    assert a.translate(gi.finger(UP, 7, 10, 10, (800, 600)), 0) == []


def test_focus_loss_cancels_every_pressed_pointer():
    a = InputAdapter((800, 600))
    a.translate(gi.finger(DOWN, 1, 10, 10, (800, 600)), 0)
    a.translate(gi.mouse_down(5, 5), 0)
    out = a.translate(pygame.event.Event(pygame.WINDOWFOCUSLOST), 0)
    assert sorted(p.id for p in out) == ["f1", "mouse"]
    assert all(p.kind == CANCEL for p in out)
    assert a.translate(gi.finger(MOVE, 1, 20, 20, (800, 600)), 0) == []
