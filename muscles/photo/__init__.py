"""Photo faces: a portrait picture animated by the same muscle model (2-D wireframe, rig, deformer, textured render)."""
