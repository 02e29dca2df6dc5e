"""Photo faces in the editor: the point-placement dialog and the window hooks."""
