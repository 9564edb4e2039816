"""Celebration stars: they rise gently from the bottom of a panel and fade (no flashing)."""

from __future__ import annotations

import math

import numpy as np
import pygame

from game.widgets.icons import icon

CELEBRATE_S = 3.0
STAR_COLOR = (246, 196, 92)


class Stars:
    def __init__(self) -> None:
        self.left = 0.0  # seconds of celebration left
        self.stars: list[list[float]] = []  # [x, y, speed, phase, size]

    @property
    def active(self) -> bool:
        return self.left > 0

    def start(self, rect: pygame.Rect, seed: int, scale: float, count: int = 14) -> None:
        self.left = CELEBRATE_S
        rng = np.random.default_rng(seed)
        self.stars = [
            [
                rect.x + rect.w * float(rng.uniform(0.08, 0.92)),
                rect.bottom - rect.h * float(rng.uniform(0.0, 0.25)),
                float(rng.uniform(60, 140)) * scale,
                -float(rng.uniform(0.0, 0.8)),
                float(rng.uniform(26, 46)) * scale,
            ]
            for _ in range(count)
        ]

    def stop(self) -> None:
        self.left = 0.0
        self.stars = []

    def update(self, dt: float) -> None:
        if self.left <= 0:
            return
        self.left = max(0.0, self.left - dt)
        for s in self.stars:
            s[1] -= s[2] * dt
            s[3] += dt
        self.stars = [s for s in self.stars if s[3] < CELEBRATE_S]

    def draw(self, surface: pygame.Surface, scale: float) -> None:
        for x, y, _speed, phase, size in self.stars if self.left > 0 else ():
            if phase < 0:
                continue
            alpha = int(255 * max(0.0, min(1.0, phase / 0.4, (CELEBRATE_S - phase) / 0.8)))
            img = icon("star", int(size), STAR_COLOR).copy()
            img.set_alpha(alpha)
            dx = math.sin(phase * 2.0 + x) * 10 * scale
            surface.blit(img, img.get_rect(center=(x + dx, y)))
