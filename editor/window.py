"""The main window: viewport in the centre, FAP panel, high-level panel and muscle panel in docks.

Seams for the other parts of the editor (documented in docs/editor.md):
`menus` (QMenu by name: File, Edit, View, Help), `undo_stack` (one QUndoStack), `pose` (the
evented PoseModel), `viewport` (`set_points`), `face`, `rig`, `deformer`, `project` (with its
`extras` dict), `set_face(face, rig)`, and `editor.sequence.hooks.install(window)` called last.

Data flow: a widget requests an edit -> `edit(key, value)` pushes an undo command -> the command
sets the pose -> `pose.changed` -> `refresh()` resolves, deforms, writes the points, renders once
and updates the panels and overlays.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QSettings, Qt, QTimer
from PySide6.QtGui import QAction, QKeySequence, QUndoStack
from PySide6.QtWidgets import (
    QApplication,
    QDockWidget,
    QLabel,
    QMainWindow,
    QMessageBox,
    QScrollArea,
    QTabWidget,
    QWidget,
)

from codec.faps import FAPS
from editor.commands import DragTracker, PoseCommand
from editor.panels.fap import FapPanel
from editor.panels.highlevel import HighLevelPanel
from editor.panels.muscle import MusclePanel
from editor.pose import PoseModel, PoseState
from editor.project import SUFFIX, Project
from editor.scene import Scene, load_scene
from editor.tuning import MuscleTuning
from editor.user_library import PoseLibrary
from editor.view.overlays import KINDS, Overlays
from editor.view.playmode import PlayMode
from editor.view.point_drag import PointDrag
from editor.view.viewport import Viewport
from editor.window_files import APP_NAME, FileActions
from editor.window_muscles import MuscleActions, RadiusDrag
from editor.window_points import PointActions
from muscles.resolve import couple_lips

ORG_NAME = "fba-studio"
#: the saved dock layout's version: a layout saved by an older window (panels on both sides) is not restored
LAYOUT_VERSION = 2
PANEL_WIDTH = 384  # the panel column, px
TIMELINE_HEIGHT = 160


def fap_label(key: str) -> str:
    kind, _, name = key.partition(":")
    if kind == "fap":
        return FAPS[int(name) - 1].name
    return f"{kind} {name}"


class MainWindow(FileActions, MuscleActions, PointActions, QMainWindow):
    """The editor window. `prompt_unsaved` can be turned off by scripts and tests."""

    prompt_unsaved = True

    def __init__(self, scene: Scene | None = None, settings: QSettings | None = None) -> None:
        super().__init__()
        self.setWindowTitle(APP_NAME)
        self.settings = settings if settings is not None else QSettings(ORG_NAME, APP_NAME)
        self.undo_stack = QUndoStack(self)
        self.drags = DragTracker()
        self.pose = PoseModel()
        self.project = Project()
        self.menus: dict[str, object] = {}
        self.scene: Scene | None = None
        self.resolved = np.zeros(len(FAPS))
        self.contributions = np.zeros(len(FAPS))
        self.selected_fp: str | None = None
        self.poses = PoseLibrary()
        #: the rig has been tuned since it was loaded or saved: saving the project saves it too
        self.rig_modified = False
        #: file suffix -> opener; the sequence part registers ".fap" and ".fba" here
        self.file_openers: dict[str, object] = {SUFFIX: self.open_project}

        self.viewport = Viewport(self)
        self.overlays = Overlays(self.viewport)
        self.playmode = PlayMode(self)
        #: what the heat map shows: ("fap", number) or ("muscle", name); the last one selected
        self.heat_source: tuple[str, object] | None = None
        self.setCentralWidget(self.viewport.widget)
        self.viewport.widget.setMinimumSize(480, 360)
        self.fap_panel = FapPanel()
        self.highlevel_panel = HighLevelPanel()
        self.muscle_panel = MusclePanel()
        self.tuning: MuscleTuning | None = None
        self.selected_muscle: str | None = None
        self._muscle_ranges: dict[str, dict[str, tuple[float, float]]] = {}
        self.docks: dict[str, QDockWidget] = {}
        left = Qt.DockWidgetArea.LeftDockWidgetArea
        self.setTabPosition(left, QTabWidget.TabPosition.North)
        self.add_dock("FAPs", self.fap_panel, left)
        self.add_dock("High level", self.highlevel_panel, left, scroll=True)
        self.add_dock("Muscles", self.muscle_panel, left, scroll=True)
        self.tabifyDockWidget(self.docks["FAPs"], self.docks["High level"])
        self.tabifyDockWidget(self.docks["FAPs"], self.docks["Muscles"])
        self.docks["FAPs"].raise_()

        self.fapu_label = QLabel("")
        self.hover_label = QLabel("")
        self.statusBar().addWidget(self.hover_label, 1)
        self.statusBar().addPermanentWidget(self.fapu_label)

        self._build_menus()
        for panel in (self.fap_panel, self.highlevel_panel):
            panel.edited.connect(self.edit)
            panel.drag.connect(self._on_drag)
        self.fap_panel.reset.connect(self.reset_faps)
        self.highlevel_panel.reset.connect(self.reset_faps)
        self.fap_panel.selected.connect(lambda n: self.set_heat_source("fap", n))
        self.muscle_panel.selected.connect(self.select_muscle)
        self.muscle_panel.edited.connect(self.edit_muscle)
        self.muscle_panel.drag.connect(self._on_drag)
        self.muscle_panel.rules_edited.connect(self.edit_rules)
        self._fold_timer = QTimer(self)
        self._fold_timer.setSingleShot(True)
        self._fold_timer.setInterval(300)
        self._fold_timer.timeout.connect(self.check_folds)
        self.fap_panel.mirror_toggled.connect(self._set_mirror)
        self.pose.changed.connect(self.refresh)
        self.undo_stack.cleanChanged.connect(self._update_title)
        self.viewport.drag_handler = RadiusDrag(self)
        self.viewport.point_handler = PointDrag(self)
        self.viewport.picks.clicked.connect(self._on_vertex_clicked)
        self.viewport.picks.hovered.connect(self._on_vertex_hovered)

        self.set_scene(scene if scene is not None else load_scene())
        self._install_extensions()
        self._default_layout()
        self._restore_settings()

    # -- seams ---------------------------------------------------------------------------------
    @property
    def face(self):
        return self.scene.face

    @property
    def rig(self):
        return self.scene.rig

    @property
    def deformer(self):
        return self.scene.deformer

    def set_face(self, face, rig=None) -> None:
        """Swap in another face (another head, a photo face) with its rig; the pose is kept."""
        if rig is None:
            from muscles.rig_build import build_rig
            from muscles.rig_file import default_rig

            rig = build_rig(face, template=default_rig())
        scene = Scene(face, rig)
        scene.rebuild_deformer()
        if self.scene is not None:
            scene.library = self.scene.library
        self.set_scene(scene)

    def set_scene(self, scene: Scene) -> None:
        self.scene = scene
        self.rig_modified = False
        fps = scene.face.fp_positions()
        focus = np.array(list(fps.values())) if fps else None
        # a photo face brings a texture and per-vertex texture coordinates (optional attributes)
        self.viewport.set_face(scene.face.points, scene.face.triangles, scene.face.colors, focus,
                               texture=getattr(scene.face, "texture", None),
                               texture_coords=getattr(scene.face, "texture_coords", None), chin=fps.get("2.1"))
        fapu = scene.fapu
        if fapu is not None:
            units = "  ".join(f"{k} {getattr(fapu, k):.4f}" for k in ("ES", "ENS", "MNS", "MW", "IRISD"))
            self.fapu_label.setText(f"FAPU (mm per unit): {units}  AU 1e-5 rad")
        if scene.missing:
            self.statusBar().showMessage("not available yet: " + "; ".join(scene.missing), 10000)
        self.on_scene_changed()
        self.refresh()

    def on_scene_changed(self) -> None:
        """Rebuild what depends on the face or rig (overlays, heat map), once per scene."""
        self.overlays.rebuild(self.scene.face, self.scene.rig)
        self.tuning = MuscleTuning(self.scene)
        self.tuning.changed.connect(self._on_muscle_changed)
        names = self.tuning.names()
        self._muscle_ranges = {n: self._slider_ranges(n) for n in names}
        self.muscle_panel.set_muscles(names)
        self.muscle_panel.rules_form.set_groups(list(getattr(self.scene.rig, "groups", {}) or {}))
        self.fap_panel.set_spans(getattr(self.scene.rig, "fold_free", None) or {})
        self.selected_muscle = None
        if self.heat_source and self.heat_source[0] == "muscle":
            self.heat_source = None
        self._update_heat_map()

    # -- overlays and heat map -----------------------------------------------------------------
    def set_overlay(self, kind: str, on: bool) -> None:
        """Show or hide an overlay (`feature_points`, `regions`, `ellipses`) or the `heat_map`."""
        if kind == "heat_map":
            self.viewport.show_heat_map(on)
        else:
            self.overlays.set_visible(kind, on)
        act = self.actions.get(f"overlay:{kind}")
        if act is not None and act.isChecked() != bool(on):
            act.blockSignals(True)
            act.setChecked(bool(on))
            act.blockSignals(False)
        self.viewport.render()

    def set_heat_source(self, kind: str, key) -> None:
        """Show the weights of a FAP (`"fap", 3`) or a muscle (`"muscle", name`) in the heat map."""
        self.heat_source = (kind, key)
        self._update_heat_map()
        self.viewport.render()

    def heat_weights(self) -> np.ndarray | None:
        d = self.scene.deformer
        if d is None or self.heat_source is None:
            return None
        kind, key = self.heat_source
        try:
            return np.asarray(d.weights(key), dtype=float)
        except (KeyError, ValueError):
            return None

    def _update_heat_map(self) -> None:
        self.viewport.set_weights(self.heat_weights())

    # -- edits ---------------------------------------------------------------------------------
    def edit(self, key: str, value) -> None:
        """Apply one requested edit (`fap:3`, `viseme:blend`, `expression:select1`) through the undo stack."""
        kind, _, name = key.partition(":")
        if kind == "fap":
            after = self.pose.with_fap(int(name), int(value))
            if self.heat_source != ("fap", int(name)) and self.viewport.heat_map:
                self.set_heat_source("fap", int(name))
        elif kind in ("viseme", "expression"):
            extra = self.pose.visible_default(kind, name, int(value))
            fields = {name: int(value), **extra}
            after = (self.pose.with_viseme if kind == "viseme" else self.pose.with_expression)(**fields)
            if extra:
                value = f"{value} ({', '.join(f'{k} {v}' for k, v in extra.items())})"
        else:
            raise KeyError(f"unknown edit key {key!r}")
        self.push_pose(after, f"set {fap_label(key)} = {value}", key)

    def push_pose(self, after: PoseState, text: str, key: str = "pose") -> None:
        before = self.pose.state()
        if after == before:
            return
        self.undo_stack.push(PoseCommand(self.pose, before, after, text, key, self.drags.token(key)))

    def reset_faps(self, numbers: list) -> None:
        nums = [n for n in numbers if n > 2]
        after = self.pose.with_reset(nums)
        if any(n <= 2 for n in numbers):
            after = PoseState(after.values, (0, 0, 0, 0), (0, 0, 0, 0, 0, 0))
        if not nums:
            label = "viseme and expression"
        else:
            label = FAPS[nums[0] - 1].name if len(nums) == 1 else f"{len(nums)} FAPs"
        self.push_pose(after, f"reset {label}", "reset")

    def reset_pose(self) -> None:
        self.push_pose(PoseState.neutral(), "reset pose", "reset")

    def _on_drag(self, key: str, active: bool) -> None:
        (self.drags.start if active else self.drags.stop)(key)

    def _set_mirror(self, on: bool) -> None:
        self.pose.mirror = bool(on)

    # -- drawing -------------------------------------------------------------------------------
    def refresh(self) -> None:
        """Resolve the pose, deform, write points into the mesh, render once, update the panels."""
        state = self.pose.state()
        self.resolved = self.scene.resolve(state)
        values = np.asarray(state.values, dtype=np.float64)
        self.contributions = np.rint(self.resolved - values).astype(np.int64)
        points = self.scene.deform(self.resolved)
        self.before_render(points)
        self.viewport.set_points(points)
        if self.playing:
            return  # only the face moves while playing (editor.view.playmode); the panels follow on stop
        # a lip FAP left at 0 moves with its inner/outer counterpart (couple_lips): its row says by how much
        moved = np.rint(couple_lips(self.resolved) - values).astype(np.int64)
        self.fap_panel.show_pose(state.values, moved)
        self.highlevel_panel.show_pose(state.viseme, state.expression, self.contributions)

    @property
    def playing(self) -> bool:
        return self.playmode.active

    def set_playing(self, on: bool) -> None:
        """Playback started or stopped (the timeline's play button): draw only what moves while playing."""
        (self.playmode.enter if on else self.playmode.leave)()

    def set_preview_while_playing(self, on: bool) -> None:
        self.playmode.use_preview = bool(on)
        if self.playing:
            self.viewport.use_preview(on)

    def before_render(self, points: np.ndarray) -> None:
        """Overlays that follow the deformed points move before the one render."""
        self.overlays.follow(points)

    # -- menus ---------------------------------------------------------------------------------
    def add_dock(self, title: str, widget, area, scroll: bool = False) -> QDockWidget:
        """Add a dock (registered in `docks` under its title, named for saveState); `scroll` wraps the widget."""
        dock = QDockWidget(title, self)
        dock.setObjectName(f"dock-{title}")
        if scroll:
            area_widget = QScrollArea()
            area_widget.setWidgetResizable(True)
            area_widget.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
            area_widget.setWidget(widget)
            widget = area_widget
        dock.setWidget(widget)
        self.addDockWidget(area, dock)
        self.docks[title] = dock
        return dock

    def add_action(self, menu: str, text: str, slot, shortcut=None, checkable: bool = False) -> QAction:
        act = QAction(text, self)
        if shortcut is not None:
            act.setShortcut(QKeySequence(shortcut))
        act.setCheckable(checkable)
        act.triggered.connect(slot)
        self.menus[menu].addAction(act)
        return act

    def _build_menus(self) -> None:
        bar = self.menuBar()
        for name in ("File", "Edit", "View", "Help"):
            self.menus[name] = bar.addMenu(f"&{name}")
        self.actions: dict[str, QAction] = {}
        a = self.actions
        a["open"] = self.add_action("File", "&Open project…", self.open_project_dialog, QKeySequence.StandardKey.Open)
        self.recent_menu = self.menus["File"].addMenu("Open &recent")
        a["save"] = self.add_action("File", "&Save project", self.save_project, QKeySequence.StandardKey.Save)
        a["save_as"] = self.add_action("File", "Save project &as…", self.save_project_as, QKeySequence("Ctrl+Shift+S"))
        self.menus["File"].addSeparator()
        a["open_face"] = self.add_action("File", "Open &face…", self.open_face_dialog, QKeySequence("Ctrl+Shift+F"))
        a["import_face"] = self.add_action("File", "&Import a head mesh…", self.import_face_dialog)
        a["save_pose"] = self.add_action("File", "Save pose to &library…", self.save_pose_dialog,
                                         QKeySequence("Ctrl+Shift+L"))
        self.pose_menu = self.menus["File"].addMenu("Load pose from library")
        a["open_library"] = self.add_action("File", "Open pose library…", self.open_pose_library_dialog)
        self.menus["File"].addSeparator()
        a["load_rig"] = self.add_action("File", "&Load rig…", self.load_rig_dialog)
        a["save_rig"] = self.add_action("File", "Save r&ig as…", self.save_rig_dialog, QKeySequence("Ctrl+Shift+R"))
        self.menus["File"].addSeparator()
        a["quit"] = self.add_action("File", "&Quit", self.close, QKeySequence.StandardKey.Quit)
        undo = self.undo_stack.createUndoAction(self, "&Undo")
        undo.setShortcut(QKeySequence.StandardKey.Undo)
        redo = self.undo_stack.createRedoAction(self, "&Redo")
        redo.setShortcut(QKeySequence.StandardKey.Redo)
        self.menus["Edit"].addAction(undo)
        self.menus["Edit"].addAction(redo)
        a["undo"], a["redo"] = undo, redo
        self.menus["Edit"].addSeparator()
        a["reset_pose"] = self.add_action("Edit", "Reset &pose", self.reset_pose, QKeySequence("Ctrl+0"))
        a["filter"] = self.add_action("Edit", "&Find FAP…", self._focus_filter, QKeySequence.StandardKey.Find)
        # a lambda, not the bound setChecked: PySide picks triggered()'s no-argument overload for a builtin slot
        a["mirror"] = self.add_action("Edit", "&Link left/right", lambda on: self.fap_panel.mirror_box.setChecked(on),
                                      QKeySequence("Ctrl+L"), checkable=True)
        self.fap_panel.mirror_box.toggled.connect(a["mirror"].setChecked)
        a["front"] = self.add_action("View", "&Front view", self._front_view, QKeySequence("Ctrl+1"))
        self.menus["View"].addSeparator()
        titles = {"feature_points": ("Feature &points", "F5"), "regions": ("Parallel muscles' &R regions", "F6"),
                  "ellipses": ("Orbicular &ellipses", "F7"), "heat_map": ("Weight &heat map", "F8")}
        for kind in (*KINDS, "heat_map"):
            text, key = titles[kind]
            a[f"overlay:{kind}"] = self.add_action("View", text, lambda on, k=kind: self.set_overlay(k, on),
                                                   QKeySequence(key), checkable=True)
        a["preview"] = self.add_action("View", "&Decimated preview while playing", self.set_preview_while_playing,
                                       checkable=True)
        a["all_regions"] = self.add_action("View", "R regions of &all muscles", self._set_all_regions,
                                           checkable=True)
        self.menus["View"].addSeparator()
        for dock in self.docks.values():
            self.menus["View"].addAction(dock.toggleViewAction())
        self.menus["View"].addSeparator()
        a["about"] = self.add_action("Help", "&About FBA Studio", self.show_about)

    def _set_all_regions(self, on: bool) -> None:
        self.overlays.set_all_regions(on)
        self.viewport.render()

    def _focus_filter(self) -> None:
        self.fap_panel.filter_box.setFocus()
        self.fap_panel.filter_box.selectAll()

    def _front_view(self) -> None:
        self.viewport.front_view()
        self.viewport.render()

    def show_about(self) -> QMessageBox:
        box = QMessageBox(self)
        box.setWindowTitle(f"About {APP_NAME}")
        box.setText(
            f"<b>{APP_NAME}</b><br>An editor, visualiser and codec for MPEG-4 facial animation "
            "(ISO/IEC 14496-2 FBA).<br>Faces are deformed with the displacement-controlling muscle model of "
            "Yu Lu, <i>MPEG-4 facial animation parameters and muscle model for sequence rendering</i> (2001)."
        )
        box.setStandardButtons(QMessageBox.StandardButton.Ok)
        box.open()
        return box

    def _restore_settings(self) -> None:
        geom = self.settings.value("window/geometry")
        if geom is not None:
            self.restoreGeometry(geom)
        state = self.settings.value("window/state")
        if state is not None:
            self.restoreState(state, LAYOUT_VERSION)
        self._fill_recent_menu()
        self._fill_pose_menu()
        self._update_title()

    def save_settings(self) -> None:
        self.settings.setValue("window/geometry", self.saveGeometry())
        self.settings.setValue("window/state", self.saveState(LAYOUT_VERSION))
        self.settings.sync()

    def _default_layout(self) -> None:
        """The face gets the room: every panel is a tab of one column on the left (the other parts' side
        docks join it), the timeline stays low, so at 1280x800 the view is about 920x590 px (it was
        495x519 with a panel column on each side). Saved layouts of this version override."""
        left = Qt.DockWidgetArea.LeftDockWidgetArea
        first = self.docks["FAPs"]
        for d in self.findChildren(QDockWidget):
            if d is first or self.dockWidgetArea(d) == Qt.DockWidgetArea.BottomDockWidgetArea:
                continue
            if self.dockWidgetArea(d) != left:
                self.addDockWidget(left, d)
            if d not in self.tabifiedDockWidgets(first):
                self.tabifyDockWidget(first, d)
        for d in self.tabifiedDockWidgets(first) + [first]:
            if d.titleBarWidget() is None:
                d.setTitleBarWidget(QWidget())  # the tab names the panel: no second title bar
        first.raise_()
        self.resize(1280, 800)
        self.resizeDocks([first], [PANEL_WIDTH], Qt.Orientation.Horizontal)
        bottom = [d for d in self.findChildren(QDockWidget)
                  if self.dockWidgetArea(d) == Qt.DockWidgetArea.BottomDockWidgetArea]
        if bottom:
            self.resizeDocks(bottom, [TIMELINE_HEIGHT] * len(bottom), Qt.Orientation.Vertical)

    def _install_extensions(self) -> None:
        """Let the sequence part (timeline, streams, export, autosave), the photo-face part, the fit dialog and
        the realistic head add their docks, menus and buttons through the window's seams."""
        from editor import realistic_head
        from editor.panels import fit_dialog
        from editor.photo import hooks as photo_hooks
        from editor.sequence import hooks as sequence_hooks

        sequence_hooks.install(self)
        photo_hooks.install(self)
        fit_dialog.install(self)
        seq = getattr(self, "sequence", None)
        if seq is not None:
            seq.timeline.play_button.toggled.connect(self.set_playing)
            self.menus["View"].addSeparator()
            self.actions["step_back"] = self.add_action("View", "Step &back one frame", lambda: self.step_frame(-1),
                                                        QKeySequence(","))
            self.actions["step_forward"] = self.add_action("View", "Step f&orward one frame",
                                                           lambda: self.step_frame(1), QKeySequence("."))
            self.actions["every_frame"] = self.add_action(
                "View", "Play &every frame (slower than real time if need be)",
                lambda on: setattr(seq.timeline, "every_frame", bool(on)), checkable=True)
        realistic_head.install(self)  # last: it may open the window on the realistic head

    def step_frame(self, delta: int) -> None:
        """Show the previous or next frame of the sequence (playback pauses)."""
        tl = self.sequence.timeline
        if tl.playing:
            tl.set_playing(False)
        tl.doc.set_playhead(tl.doc.playhead + int(delta))

    def closeEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        if not self.maybe_discard():
            event.ignore()
            return
        self.save_settings()
        self.viewport.close()
        event.accept()
        super().closeEvent(event)


def application(argv: list[str] | None = None) -> QApplication:
    app = QApplication.instance() or QApplication(argv or [])
    app.setApplicationName(APP_NAME)
    app.setOrganizationName(ORG_NAME)
    return app
