"""editor: the Qt (PySide6 + pyvistaqt) window: views and controllers only."""
