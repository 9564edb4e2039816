import os

# Headless everywhere: pygame gets an offscreen video driver and silent audio; per-user data
# goes to a temp folder per test session unless a test sets its own.
os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
