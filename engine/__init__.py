"""The Sketch Express core (thesis §3.5): strokes → curves → canvases → rig → poses → timeline.

Pure numpy/scipy/trimesh; nothing here imports pygame, and only engine/render/ imports moderngl.
Import the submodules (``engine.solve``, ``engine.pose``, …); this package re-exports nothing,
so ``engine.solve`` is always the module, never a function of the same name.
"""
