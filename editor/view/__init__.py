"""The 3-D view: the PyVista viewport and the muscle overlays drawn on the face."""
