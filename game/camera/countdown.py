"""The 3-2-1 before a photo is taken."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Countdown:
    """3-2-1: ``start()``, then ``update(dt)``; ``number`` is 3, 2, 1 while running and
    ``fired`` becomes True once when it reaches zero."""

    seconds: float = 3.0
    left: float = -1.0
    fired: bool = False

    @property
    def running(self) -> bool:
        return self.left > 0

    @property
    def number(self) -> int:
        return int(np.ceil(self.left)) if self.running else 0

    @property
    def fraction(self) -> float:
        """0..1 through the current second (drives a gentle ring)."""
        return 0.0 if not self.running else 1.0 - (self.left - np.floor(self.left - 1e-9))

    def start(self) -> None:
        self.left = self.seconds
        self.fired = False

    def cancel(self) -> None:
        self.left = -1.0

    def update(self, dt: float) -> bool:
        """True on the update where it reaches zero."""
        if not self.running:
            return False
        self.left -= dt
        if self.left <= 0:
            self.left = -1.0
            self.fired = True
            return True
        return False
