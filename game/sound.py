"""Gentle sound effects synthesized in code (numpy → pygame.mixer), toggleable.

Soft sine tones with a slow attack and an exponential decay, low volume, pentatonic pitches:
nothing harsh, nothing that sounds like a mistake. When no audio device exists the effects are
silently off (the game never depends on sound)."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import threading

import numpy as np

log = logging.getLogger(__name__)

RATE = 22050

# name -> list of (frequency Hz, start s, duration s, gain)
EFFECTS: dict[str, list[tuple[float, float, float, float]]] = {
    "tap": [(659.3, 0.0, 0.12, 0.35)],
    "draw": [(523.3, 0.0, 0.10, 0.2)],
    "curve": [(587.3, 0.0, 0.22, 0.35), (784.0, 0.06, 0.25, 0.25)],
    "edit": [(698.5, 0.0, 0.10, 0.25)],
    "erase": [(440.0, 0.0, 0.18, 0.3), (392.0, 0.07, 0.2, 0.2)],
    "save": [(523.3, 0.0, 0.2, 0.3), (659.3, 0.09, 0.2, 0.3), (784.0, 0.18, 0.35, 0.3)],
    "preset": [(587.3, 0.0, 0.25, 0.3), (880.0, 0.08, 0.3, 0.2)],
    "swap": [(440.0, 0.0, 0.15, 0.25), (587.3, 0.08, 0.2, 0.25)],
    "soft": [(392.0, 0.0, 0.25, 0.2)],
}


def synthesize(notes: list[tuple[float, float, float, float]], rate: int = RATE) -> np.ndarray:
    """Mono float32 samples in [-1, 1] for a list of (freq, start, duration, gain) notes."""
    length = max(start + dur for _f, start, dur, _g in notes) + 0.05
    out = np.zeros(int(length * rate), np.float64)
    for freq, start, dur, gain in notes:
        n = int(dur * rate)
        t = np.arange(n) / rate
        attack = np.minimum(1.0, t / 0.012)
        env = attack * np.exp(-t * 5.0 / dur)
        tone = np.sin(2 * np.pi * freq * t) + 0.15 * np.sin(4 * np.pi * freq * t)
        i = int(start * rate)
        out[i : i + n] += gain * env * tone
    peak = np.abs(out).max()
    if peak > 0.6:
        out *= 0.6 / peak
    return out.astype(np.float32)


PENTATONIC = (261.63, 293.66, 329.63, 392.0, 440.0, 523.25)


def music_loop(rate: int = RATE, bpm: float = 66.0, bars: int = 4, seed: int = 7) -> np.ndarray:
    """A calm looping tune (mono float32): soft pentatonic notes over a quiet open fifth.
    Deterministic; starts and ends at silence so the loop has no click."""
    beat = 60.0 / bpm
    beats = bars * 4
    n = int(beats * beat * rate)
    out = np.zeros(n, np.float64)
    t_all = np.arange(n) / rate
    for f, g in ((130.81, 0.05), (196.0, 0.035)):  # the pad: C3 + G3, slowly breathing
        out += (
            g
            * np.sin(2 * np.pi * f * t_all)
            * (0.75 + 0.25 * np.sin(2 * np.pi * t_all / (beats * beat)))
        )
    rng = np.random.default_rng(seed)
    step = 2
    for b in range(beats):
        if b % 4 == 3 and rng.random() < 0.6:
            continue  # breathing space
        step = int(np.clip(step + rng.choice([-1, 0, 1, 1, -1, 2, -2]), 0, len(PENTATONIC) - 1))
        freq = PENTATONIC[step]
        dur = beat * (2.0 if b % 4 == 2 else 1.2)
        m = int(dur * rate)
        t = np.arange(m) / rate
        env = np.minimum(1.0, t / 0.04) * np.exp(-t * 3.0 / dur)
        i = int(b * beat * rate)
        seg = 0.12 * env * (np.sin(2 * np.pi * freq * t) + 0.2 * np.sin(4 * np.pi * freq * t))
        end = min(n, i + m)
        out[i:end] += seg[: end - i]
    fade = int(0.05 * rate)
    out[:fade] *= np.linspace(0, 1, fade)
    out[-fade:] *= np.linspace(1, 0, fade)
    peak = np.abs(out).max()
    if peak > 0.35:
        out *= 0.35 / peak
    return out.astype(np.float32)


PROBE_TIMEOUT_S = 5.0
_PROBE = (
    "import os; os.environ['PYGAME_HIDE_SUPPORT_PROMPT'] = '1'; import pygame; "
    f"pygame.mixer.init(frequency={RATE}, size=-16, channels=2); pygame.mixer.quit()"
)


def probe_audio(timeout_s: float = PROBE_TIMEOUT_S) -> bool:
    """Whether the audio device opens within ``timeout_s``, tried in a child process (killed
    when it hangs). Logs why not."""
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE],
            capture_output=True,
            timeout=timeout_s,
            check=False,
        )
    except subprocess.TimeoutExpired:
        log.warning("no sound: the audio device did not open within %.0f s", timeout_s)
        return False
    except OSError as exc:
        log.warning("no sound: could not test the audio device (%s)", exc)
        return False
    if done.returncode != 0:
        last = done.stderr.decode(errors="replace").strip().splitlines()[-1:] or [""]
        log.info("no sound: the audio device did not open (%s)", last[0])
        return False
    return True


class Sounds:
    """``play(name)`` plays one of :data:`EFFECTS` when enabled and a mixer is available."""

    def __init__(self, enabled: bool = True, volume: float = 0.5, music: bool = False) -> None:
        self.enabled = enabled
        self.music = False
        self._music_sound = None
        self.volume = volume
        self._sounds: dict = {}
        self._ready: bool | None = None
        self._opening: threading.Thread | None = None
        self._mixer_lock = threading.Lock()
        self._closed = False
        self.played: list[str] = []  # names asked for while enabled (tests)

    def open_in_background(self, timeout_s: float = PROBE_TIMEOUT_S) -> None:
        """Open the audio device without ever holding up the game: a child process tries it
        first (``pygame.mixer.init`` blocks the whole interpreter while a sound server or
        device does not answer); only when that worked within ``timeout_s`` does the game open
        it, on a thread. Until then, and for good when it fails, the game plays silently."""
        if self._ready is not None or self._opening is not None:
            return

        def run() -> None:
            if os.environ.get("SDL_AUDIODRIVER") != "dummy" and not probe_audio(timeout_s):
                self._ready = False
                return
            with self._mixer_lock:  # close() waits for this, then pygame may quit
                if self._closed:
                    return
                if self._init() and self.music:
                    self.set_music(True)

        self._opening = threading.Thread(target=run, name="audio-open", daemon=True)
        self._opening.start()

    def close(self) -> None:
        """Before ``pygame.quit()``: waits for a mixer open in progress on the audio thread
        (quitting SDL under it crashes) and stops a later one from starting."""
        with self._mixer_lock:
            self._closed = True

    def _init(self) -> bool:
        if self._ready is not None:
            return self._ready
        opening = self._opening
        if opening is not None and opening is not threading.current_thread():
            return False  # still opening in the background: silent for now, never blocking
        try:
            import pygame

            if not pygame.mixer.get_init():
                pygame.mixer.init(frequency=RATE, size=-16, channels=2)
            freq, _size, channels = pygame.mixer.get_init()
            for name, notes in EFFECTS.items():
                mono = synthesize(notes, freq)
                pcm = (mono * 32767).astype(np.int16)
                data = np.repeat(pcm[:, None], channels, axis=1) if channels > 1 else pcm
                snd = pygame.sndarray.make_sound(np.ascontiguousarray(data))
                snd.set_volume(self.volume)
                self._sounds[name] = snd
            self._ready = True
        except Exception as exc:  # no audio device: the game plays silently
            log.info("sound effects off: %s", exc)
            self._ready = False
        return self._ready

    def play(self, name: str) -> None:
        if not self.enabled:
            return
        self.played.append(name)
        if self._init() and name in self._sounds:
            self._sounds[name].play()

    def set_music(self, on: bool) -> None:
        """Start or stop the looping tune (quiet, under the effects)."""
        self.music = on
        if not self._init():
            return
        import pygame

        if on:
            if self._music_sound is None:
                freq, _size, channels = pygame.mixer.get_init()
                pcm = (music_loop(freq) * 32767).astype(np.int16)
                data = np.repeat(pcm[:, None], channels, axis=1) if channels > 1 else pcm
                self._music_sound = pygame.sndarray.make_sound(np.ascontiguousarray(data))
                self._music_sound.set_volume(0.6)
            self._music_sound.play(loops=-1)
        elif self._music_sound is not None:
            self._music_sound.stop()

    def set_enabled(self, on: bool) -> None:
        self.enabled = on
        if not on and self._ready:
            for snd in self._sounds.values():
                snd.stop()
