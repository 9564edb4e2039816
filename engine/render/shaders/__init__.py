"""GLSL sources of the renderer, loaded by name through engine.render.shaders."""
