"""File ▸ Get the realistic head (ICT-FaceKit, MIT)…: download it once (progress, cancel), then open it.

`install(window)` adds the action to the File menu and, when the settings remember the head
(``face/startup``) and its files are in the cache (or in ``$FBA_STUDIO_DATA``), opens the window on it.
The download and the conversion run in a worker thread (muscles.faces.fetch, muscles.faces.ict); the window
only opens the result, so the interface stays live and Cancel stops the download between blocks.
"""

from __future__ import annotations

from PySide6.QtCore import QThread, Signal
from PySide6.QtGui import QAction
from PySide6.QtWidgets import QMessageBox, QProgressDialog

from codec.errors import FbaError

NAME = "ict-facekit"
ACTION_TEXT = "Get the realistic head (ICT-FaceKit, MIT)…"
STARTUP_KEY = "face/startup"


class Fetcher(QThread):
    """Fetches the kit's files and converts the head; reports progress, a one-line failure, or the notice."""

    progressed = Signal(str, int, int)
    failed = Signal(str)
    finished_ok = Signal(list, str)  # files downloaded now, the licence notice

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self.cancel_requested = False

    def run(self) -> None:
        from muscles.faces.fetch import KITS, fetch, licence_text  # noqa: PLC0415
        from muscles.faces.ict import named_face  # noqa: PLC0415

        kit = KITS[NAME]
        try:
            paths, got = fetch(kit, progress=self.progressed.emit, cancelled=lambda: self.cancel_requested)
            named_face(NAME)  # converted once, into the cache, here rather than in the window's thread
        except (FbaError, OSError) as e:
            self.failed.emit(str(e))
            return
        self.finished_ok.emit(got, f"{kit.title}\n\n{licence_text(kit, paths)}")


def available() -> bool:
    """The kit's files are here (checked) and nothing needs downloading."""
    from muscles.faces.fetch import KITS, local_files  # noqa: PLC0415

    try:
        return local_files(KITS[NAME]) is not None
    except FbaError:
        return False


def install(window) -> None:
    """Add the action after *Import a head mesh…*; open the head at start when the settings remember it."""
    act = QAction(ACTION_TEXT, window)
    act.triggered.connect(lambda: get_realistic_head(window))
    menu = window.menus["File"]
    acts = menu.actions()
    after = window.actions.get("import_face")
    nxt = acts[acts.index(after) + 1] if after in acts and acts.index(after) + 1 < len(acts) else None
    if nxt is not None:
        menu.insertAction(nxt, act)
    else:
        menu.addAction(act)
    window.actions["get_realistic_head"] = act
    if window.settings.value(STARTUP_KEY, "") == NAME and available():
        open_head(window)


def open_head(window) -> bool:
    """Open the head in the window (its rig built from its feature points) and remember it for next time."""
    if not window.open_face(NAME):
        return False
    window.settings.setValue(STARTUP_KEY, NAME)
    window.statusBar().showMessage(f"{NAME}: {window.face.n_vertices} vertices (ICT-FaceKit, MIT licence)", 10000)
    return True


def get_realistic_head(window, wait: bool = False) -> Fetcher | None:
    """Open the head, downloading it first if need be (a progress dialog with Cancel). ``wait``: block until
    the worker ends (scripts, tests). Returns the worker, or None when no download was needed."""
    if available():
        open_head(window)
        return None
    dialog = QProgressDialog("Getting the realistic head (ICT-FaceKit)…", "Cancel", 0, 0, window)
    dialog.setWindowTitle("ICT-FaceKit")
    dialog.setMinimumDuration(0)
    worker = Fetcher(window)

    def progressed(name: str, done: int, total: int) -> None:
        dialog.setLabelText(f"Downloading {name}: {done // 1024} of {total // 1024 or '?'} KiB")
        if total:
            dialog.setMaximum(total)
            dialog.setValue(min(done, total))

    def failed(text: str) -> None:
        dialog.close()
        window.error(text)

    def succeeded(got: list, notice: str) -> None:
        dialog.close()
        if open_head(window) and got:  # the kit's MIT notice, on first download
            QMessageBox.information(window, "ICT-FaceKit licence", notice)

    def cancel() -> None:
        worker.cancel_requested = True

    worker.progressed.connect(progressed)
    worker.failed.connect(failed)
    worker.finished_ok.connect(succeeded)
    dialog.canceled.connect(cancel)
    window.realistic_head_worker = worker  # kept alive while it runs
    worker.start()
    dialog.show()
    if wait:
        worker.wait()
    return worker
