"""The docs' screenshots, taken from the real window (`python -m editor.shots.window`, `.timeline`)."""
