"""Sequences in the editor: keyframe model, timeline, playback, streams, export, autosave and recovery."""
