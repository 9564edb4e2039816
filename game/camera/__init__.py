"""What the camera modes (Mimic your picture, Mirror, and any later mode that watches the
child's face) are made of, outside the scenes, one thing a file:

- :mod:`~game.camera.source`: which camera to open, the shared dlib tracker, the analyzer;
- :mod:`~game.camera.worker`: analysing frames off the main thread, one-off background jobs;
- :mod:`~game.camera.texts`: the kind words for camera and face states, the translatable hints;
- :mod:`~game.camera.calibration`: the "make a calm face" step;
- :mod:`~game.camera.match`: the meter/scoring controller (hold a match, measure a photo);
- :mod:`~game.camera.attempts`: attempts through the event log and the therapist's session;
- :mod:`~game.camera.countdown`: the 3-2-1 before a photo;
- :mod:`~game.camera.photo`, :mod:`~game.camera.photo_files`, :mod:`~game.camera.photo_panel`:
  the photo pipeline (a photo in memory and its analysis; photo files; the photo on the panel);
- :mod:`~game.camera.targets`: what Mirror asks the child to copy.

The scenes (game/scenes/photo_capture.py, photo_picker.py, mimic.py, mirror.py) only wire
widgets to these; drawing helpers are in game/widgets/camera_view.py."""
