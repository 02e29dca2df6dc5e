"""The 3-D view as a native window that VTK renders into directly (X11), with pyvista's plotter API.

Why: pyvistaqt's QtInteractor is a QOpenGLWidget. Qt then composes the *whole* main window through
OpenGL every time the view changes (the widgets' pixels uploaded as a texture, the window drawn and
swapped); on software GL (llvmpipe) that costs about as much as rendering the face. Measured here at
1280x800 under load (a face updated and rendered per frame, a plot beside it): 7-8 fps through the
QOpenGLWidget, 14-17 fps with VTK's own QWidget-based interactor, which swaps only its own window.

What differs for callers: `QWidget.grab()` cannot read a native GL window, so screenshots of the whole
window paste the view's own render into the grab (`editor.shots.window`). Off X11 (Wayland, offscreen)
the view falls back to pyvistaqt's widget (`make_interactor`).
"""

from __future__ import annotations

import os

from PySide6.QtGui import QGuiApplication
from pyvista.plotting.plotter import BasePlotter
from pyvista.plotting.render_window_interactor import RenderWindowInteractor
from vtkmodules.qt.QVTKRenderWindowInteractor import QVTKRenderWindowInteractor
from vtkmodules.vtkRenderingCore import vtkRenderWindow

#: set to "qopenglwidget" to use pyvistaqt's widget even on X11 (to compare, or where the native one fails)
VIEW_ENV = "FBA_STUDIO_VIEW"


class NativeInteractor(QVTKRenderWindowInteractor, BasePlotter):
    """A pyvista plotter drawn by VTK into this widget's own X window."""

    native = True

    def __init__(self, parent=None, multi_samples: int = 0) -> None:
        init = BasePlotter.__init__
        # Qt's widget __init__ continues the cooperative super() chain into BasePlotter with no arguments
        # (pyvistaqt works around the same): no-op it for that call, then initialise it for real
        BasePlotter.__init__ = lambda *a, **k: None
        rw = vtkRenderWindow()
        display = _qt_display()
        if display:
            # VTK draws through Qt's own X connection instead of opening one (set before the widget hands VTK
            # its window, which would open one): a connection of VTK's is closed only when the render window
            # is destroyed, at exit, when the X server may be gone already (a virtual screen stopped by the
            # test runner), and Xlib then ends the process with status 1
            rw.SetDisplayId(f"_{display:016x}_p_void")
        try:
            QVTKRenderWindowInteractor.__init__(self, parent, rw=rw)
        finally:
            BasePlotter.__init__ = init
        BasePlotter.__init__(self)
        self.interactor = self
        try:
            self.render_window = rw
        except AttributeError:  # older pyvista: the attribute is read-only
            self.ren_win = rw
        rw.SetMultiSamples(multi_samples)
        for renderer in self.renderers:
            rw.AddRenderer(renderer)
        self._off_screen = False
        self.iren = RenderWindowInteractor(self, interactor=rw.GetInteractor())
        self.iren.interactor.RemoveObservers("MouseMoveEvent")
        self.iren.initialize()
        self.enable_trackball_style()
        self._observers = {}
        self.iren.add_observer("KeyPressEvent", self.key_press_event)
        self.reset_key_events()
        self._first_time = False  # pyvista: this plotter renders by itself
        self._rendered = True
        self._closed = False

    def _render(self, *args, **kwargs) -> None:
        if self._closed:
            return None
        return BasePlotter.render(self, *args, **kwargs)

    def render(self) -> None:
        if not self._closed:
            BasePlotter.render(self)

    def close(self) -> bool:
        """Finalize and *delete* the render window now, while the X server is surely there: VTK destroying
        its GL context later (at exit, the server possibly gone) makes Xlib end the process with status 1."""
        if self._closed:
            return True
        self._closed = True
        rw = self._RenderWindow
        try:
            BasePlotter.close(self)
        finally:
            QVTKRenderWindowInteractor.close(self)
            if rw is not None:
                rw.Finalize()
                self._Iren.SetRenderWindow(None)
                self._RenderWindow = None
        return True

    def paintEvent(self, ev) -> None:  # noqa: N802 (Qt's name)
        if not self._closed:
            super().paintEvent(ev)

    def resizeEvent(self, ev) -> None:  # noqa: N802
        if not self._closed:
            super().resizeEvent(ev)

    def closeEvent(self, ev) -> None:  # noqa: N802
        if self._RenderWindow is not None:
            super().closeEvent(ev)


def _qt_display() -> int:
    """The address of Qt's Xlib Display (0 when there is none)."""
    try:
        return int(QGuiApplication.instance().nativeInterface().display() or 0)
    except (AttributeError, TypeError):
        return 0


def make_interactor(parent=None, multi_samples: int = 0):
    """The view's plotter: native on X11 unless $FBA_STUDIO_VIEW says otherwise, else pyvistaqt's."""
    if QGuiApplication.platformName() == "xcb" and os.environ.get(VIEW_ENV, "native") == "native":
        return NativeInteractor(parent, multi_samples=multi_samples)
    from pyvistaqt import QtInteractor  # noqa: PLC0415

    return QtInteractor(parent, multi_samples=multi_samples, auto_update=False)
