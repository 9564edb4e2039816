# buildaface — every target sets itself up: the venv, the package, the Debian libraries.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
APT_PACKAGES := libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri xvfb xauth xdotool
STAMP := $(VENV)/.installed

export SDL_AUDIODRIVER ?= dummy

.PHONY: play test lint format bench system venv docs screenshots screenshots-x11 contact-sheet clean mutants

play: venv
	$(BIN)/buildaface play $(ARGS)

test: venv
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	SDL_VIDEODRIVER=offscreen $(BIN)/python -m pytest $(PYTEST_ARGS)

lint: venv
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: venv
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: venv
	SDL_VIDEODRIVER=offscreen $(BIN)/buildaface bench --json

# plant known bugs one at a time in a copy of the tree and report which survive (tests/mutants.py,
# docs/mutants.md); not part of `make test`: it takes minutes
mutants: venv
	SDL_VIDEODRIVER=offscreen $(BIN)/python -m tests.mutants --report docs/mutants.md

# every game scene at 1280x720 and 1024x768, driven by synthetic pointer events (docs/game.md)
screenshots: venv
	SDL_VIDEODRIVER=offscreen $(BIN)/buildaface play --screenshots docs/screenshots
	SDL_VIDEODRIVER=offscreen $(BIN)/python -m tests.game.test_mirror docs/screenshots

# the same scenes in a real window (Xvfb, SDL defaults, xdotool taps), read back from the X
# server into build/x11-shots to look at (bench/xshots.py)
screenshots-x11: venv
	$(BIN)/python -m bench.xshots build/x11-shots

# every shipped character x every preset pose, rendered offscreen (docs/rendering.md)
contact-sheet: venv
	$(BIN)/buildaface contact-sheet --out docs/contact_sheet.png

venv: system $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,bench]"
	touch $(STAMP)

# Debian libraries for EGL/GL (moderngl offscreen), Xvfb and xdotool (the real-window tests).
system:
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = "0" ] && command -v apt-get >/dev/null; then \
	    echo "installing Debian packages:$$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	  else \
	    echo "Missing Debian packages:$$missing"; \
	    echo "Run: sudo apt-get install$$missing"; exit 1; \
	  fi; \
	fi

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache build *.egg-info
