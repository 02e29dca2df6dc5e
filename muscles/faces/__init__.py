"""Faces: the face mesh and its file, the built-in head's generator, and other faces (import, calibration,
CANDIDE-3, feature-point files)."""
