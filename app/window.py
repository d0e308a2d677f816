"""The main window: the route in the middle, categories and problems on the left, the
composite on the right; menus, toolbar, shortcuts, drag and drop, recent files, sessions,
exports and the floor plan. Everything it shows comes from its `Document`."""
from __future__ import annotations

import os

from PySide6.QtCore import QByteArray, Qt, QTimer
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import (QApplication, QDialog, QDockWidget, QFileDialog,
                               QInputDialog, QLabel, QMainWindow, QMessageBox,
                               QProgressDialog, QToolBar)

from sims_core import __version__, discover
from sims_core.errors import SimsError
from sims_core.settings import METHODS, Settings, differences, nearest_preset, preset_of

from . import exports, prefs, report, session
from .qapp import apply_palette
from .document.changes import PHOTO_SETTINGS
from .document.model import Document
from .panels.categories import CategoriesPanel
from .panels.calibration import CalibrationPanel, TITLES as CALIBRATION_TITLES
from .panels.problems import ProblemsPanel
from .views.composite import CompositePanel
from .views.route import RouteView
from .views.signals import SignalsView
from .views.steady import SteadyText

LOG_FILTER = "Walks and sessions (*.dat *.DAT *.csv *.CSV *.json);;Walk logs (*.dat *.DAT);;" \
             "CSV (*.csv *.CSV);;Sessions (*.sims.json *.json);;All files (*)"


#: bumped when the default arrangement of the docks changes, so a layout saved with the
#: old one is not restored over it (2: the right-hand panels run the full height)
LAYOUT_REVISION = "2"


def default_size() -> tuple:
    """Most of the screen, up to 1600 × 1000 (a saved geometry replaces it)."""
    screen = QApplication.primaryScreen()
    if screen is None:
        return 1400, 860
    g = screen.availableGeometry()
    return (max(1000, min(1600, int(g.width() * 0.94))),
            max(700, min(1000, int(g.height() * 0.94))))


#: a folder looked through in less than this (s) opens at once; longer, in the background
DISCOVER_INLINE_S = 0.1


class MainWindow(QMainWindow):
    def __init__(self, quiet: bool = False):
        super().__init__()
        self.setObjectName("simsMainWindow")
        self.quiet = quiet              # automation: messages are recorded, not shown
        self.messages: list[str] = []
        self.doc = Document(self)
        self.doc.settings = self.default_settings()     # the user's default, if any
        self.route = RouteView(self.doc)
        self.setCentralWidget(self.route)
        self.categories = CategoriesPanel(self.doc)
        self.problems = ProblemsPanel(self.doc)
        self.composite = CompositePanel(self.doc)
        from .panels.live import LivePanel
        from .views.coverage import CoverageView
        from .panels.constraints import ConstraintsPanel
        self.live_panel = LivePanel(self)
        self.coverage = CoverageView(self.doc)
        self.constraints = ConstraintsPanel(self.doc, self)
        from .panels.record import RecordPanel
        self.record = RecordPanel(self.doc, self)
        self.constraints.show_walked.toggled.connect(self.route.set_show_walked)
        self.route.partner.connect(lambda a, b: (self.constraints.other.setValue(b + 1),
                                                 self.docks["constraints"].raise_()))
        self.docks = {}
        for key, title, widget, area in (
                ("categories", "Categories", self.categories, Qt.DockWidgetArea.LeftDockWidgetArea),
                ("composite", "Composite", self.composite, Qt.DockWidgetArea.RightDockWidgetArea),
                ("problems", "Problems", self.problems, Qt.DockWidgetArea.BottomDockWidgetArea),
                ("live", "Live", self.live_panel, Qt.DockWidgetArea.LeftDockWidgetArea),
                ("constraints", "Route constraints", self.constraints,
                 Qt.DockWidgetArea.LeftDockWidgetArea),
                ("coverage", "Coverage", self.coverage, Qt.DockWidgetArea.RightDockWidgetArea),
                ("record", "Record", self.record, Qt.DockWidgetArea.LeftDockWidgetArea)):
            self._add_dock(key, title, widget, area)
        self.tabifyDockWidget(self.docks["categories"], self.docks["live"])
        self.tabifyDockWidget(self.docks["live"], self.docks["constraints"])
        self.tabifyDockWidget(self.docks["constraints"], self.docks["record"])
        self.docks["categories"].raise_()
        # the lab's panels: calibration (tabs beside the composite) and the step signal
        self.calibration = {k: CalibrationPanel(self.doc, k) for k in CALIBRATION_TITLES}
        self.signals = SignalsView(self.doc)
        from .panels.reference import ReferencePanel
        from .panels.replay import ReplayPanel
        from .panels.sweeps import SweepsPanel
        from .views.headings import HeadingView
        self.headings = HeadingView(self.doc, link_to=self.signals.plot.getPlotItem())
        self.reference = ReferencePanel(self.doc)
        self.sweeps = SweepsPanel(self.doc)
        self.replay = ReplayPanel(self.doc)
        for key, title, widget, area in (
                *((k, t, self.calibration[k], Qt.DockWidgetArea.RightDockWidgetArea)
                  for k, t in CALIBRATION_TITLES.items()),
                ("signals", "Step signal", self.signals, Qt.DockWidgetArea.BottomDockWidgetArea),
                ("headings", "Heading plots", self.headings,
                 Qt.DockWidgetArea.BottomDockWidgetArea),
                ("reference", "Reference", self.reference, Qt.DockWidgetArea.RightDockWidgetArea),
                ("sweeps", "Sweeps", self.sweeps, Qt.DockWidgetArea.RightDockWidgetArea)):
            self._add_dock(key, title, widget, area)
        self.tabifyDockWidget(self.docks["composite"], self.docks["steps"])
        self.tabifyDockWidget(self.docks["steps"], self.docks["heading"])
        self.docks["composite"].raise_()
        for d in self.docks.values():     # a tab brought up: its view draws what it skipped
            d.visibilityChanged.connect(lambda on, d=d: on and QTimer.singleShot(
                0, lambda: getattr(d.panel, "catch_up", lambda: None)()))
            d.visibilityChanged.connect(lambda _on: QTimer.singleShot(0, self._whole_tab_names))
        self.tabifyDockWidget(self.docks["heading"], self.docks["reference"])
        self.tabifyDockWidget(self.docks["reference"], self.docks["sweeps"])
        self.tabifyDockWidget(self.docks["problems"], self.docks["signals"])
        self.tabifyDockWidget(self.docks["signals"], self.docks["headings"])
        self.docks["problems"].raise_()   # what an inspector needs first; the signal a tab away
        self.tabifyDockWidget(self.docks["composite"], self.docks["coverage"])
        self.docks["coverage"].hide()     # the photographer's guide: it comes with a live rig
        self.docks["composite"].raise_()
        # the right-hand panels run the window's full height (the composite needs it); the
        # route keeps the middle, with Problems and the plots beneath it
        self.setCorner(Qt.Corner.BottomRightCorner, Qt.DockWidgetArea.RightDockWidgetArea)
        self.resizeDocks([self.docks["composite"], self.docks["categories"]], [500, 300],
                         Qt.Orientation.Horizontal)
        self.resizeDocks([self.docks["problems"]], [190], Qt.Orientation.Vertical)
        # the replay: a transport bar along the bottom, the width of the window
        self.replay_bar = QToolBar("Replay", self)
        self.replay_bar.setObjectName("replayToolbar")
        self.replay_bar.setMovable(False)
        self.replay_bar.addWidget(self.replay)
        self.addToolBar(Qt.ToolBarArea.BottomToolBarArea, self.replay_bar)
        # (SteadyText: a streamed walk's summary changes ten times a second)
        self.summary = SteadyText(sample="sample_walk: 8,103 records, 297 s · kalman · 179 "
                                         "steps · path 179.0 steps · 20 viewpoints")
        self.summary.setObjectName("statusSummary")
        # a steady text: a QLabel here re-laid out the whole window at every task while the
        # rig streams (the heading series continue twice a second)
        self.busy_label = SteadyText(sample="working…", align=Qt.AlignmentFlag.AlignRight)
        self.statusBar().addWidget(self.summary, 1)
        self.statusBar().addPermanentWidget(self.busy_label)
        # which preset is in force, and what differs from it (Settings menu)
        self.preset_label = QLabel("")
        self.preset_label.setObjectName("presetLabel")
        self.statusBar().addPermanentWidget(self.preset_label)
        self.progress: QProgressDialog | None = None
        self._build_actions()
        self._preset_shown()
        self.setAcceptDrops(True)
        self.resize(*default_size())

        d = self.doc
        d.loaded.connect(self._loaded)
        d.routeChanged.connect(self._summary)
        d.photosChanged.connect(self._summary)
        d.settingsChanged.connect(self._settings)
        d.failed.connect(self.show_error)
        d.busyChanged.connect(lambda b: self.busy_label.setText("working…" if b else ""))
        d.progress.connect(self._progress)
        d.compositeChanged.connect(self._actions_state)
        d.floorPlanChanged.connect(self._actions_state)
        d.modifiedChanged.connect(self._title)
        # a library walk's site is shown in the library's list: written to its manifest
        # once the typing pauses
        self._site_timer = QTimer(self)
        self._site_timer.setSingleShot(True)
        self._site_timer.setInterval(600)
        self._site_timer.timeout.connect(self._library_site)
        d.recordChanged.connect(self._site_timer.start)
        self.route.status.connect(lambda t: self.statusBar().showMessage(t, 15000))
        self.problems.offsetRequested.connect(self.ask_offset)
        self.problems.problemActivated.connect(self.problem_action)
        self._initial_layout = self.saveState(self._layout_version())  # View ▸ Reset layout
        from . import a11y
        a11y.fill(self)                 # every control named for a screen reader
        a11y.focus_frames(self)         # and the focused view framed
        d.loaded.connect(lambda: QTimer.singleShot(0, lambda: a11y.fill(self)))
        d.loaded.connect(lambda: QTimer.singleShot(0, self._whole_tab_names))
        self._restore_layout()
        self._title()
        self._summary()
        self._actions_state()
        from .firstrun import install as welcome    # the three ways in, while no walk is open
        self.welcome = welcome(self)

    # --- actions and menus ----------------------------------------------------------------
    #: docks whose panels scroll when the window is small: they shrink before the route does
    #: (the settings panels scroll of their own)
    SCROLLED = ("categories", "live", "constraints", "record", "reference", "sweeps",
                "headings", "composite", "signals", "problems")

    def _add_dock(self, key, title, widget, area):
        from PySide6.QtWidgets import QFrame, QScrollArea
        d = QDockWidget(title, self)
        d.setObjectName(f"{key}Dock")
        d.panel = widget
        if key in self.SCROLLED:
            sc = QScrollArea()
            sc.setObjectName(f"{key}Scroll")
            sc.setWidgetResizable(True)
            sc.setFrameShape(QFrame.Shape.NoFrame)
            sc.setWidget(widget)
            sc.setMinimumSize(120, 60)
            sc.setFocusPolicy(Qt.FocusPolicy.NoFocus)   # Tab goes to what it holds
            d.setWidget(sc)
        else:
            d.setWidget(widget)
        self.addDockWidget(area, d)
        self.docks[key] = d
        return d

    def _act(self, text, slot, shortcut=None, tip=None, name=None, checkable=False):
        a = QAction(text, self)
        if shortcut is not None:
            if isinstance(shortcut, (list, tuple)):
                a.setShortcuts([QKeySequence(s) for s in shortcut])
            else:
                a.setShortcut(QKeySequence(shortcut))
        if tip:
            a.setStatusTip(tip)
            a.setToolTip(tip)
        a.setCheckable(checkable)
        a.setObjectName(name or text.replace("…", "").replace("&", "").strip())
        if slot is not None:
            a.triggered.connect(slot)
        self.addAction(a)
        return a

    def _build_actions(self):
        A = self._act
        self.a_open = A("&Open…", self.ask_open, QKeySequence.StandardKey.Open,
                        "Open a walk log, a CSV or a saved session", "open")
        self.a_open_folder = A("Open &folder…", self.ask_open_folder, "Ctrl+Shift+O",
                               "Open a USB drive or walk folder: its logs and photos are found",
                               "openFolder")
        self.a_photos = A("Open &photo folder…", self.ask_photos, None,
                          "Match a folder of photos to the open walk", "openPhotos")
        self.a_save = A("&Save session", self.save, QKeySequence.StandardKey.Save,
                        "Save the walk, photos, settings, categories and plan", "save")
        self.a_save_as = A("Save session &as…", self.save_as, QKeySequence.StandardKey.SaveAs,
                           name="saveAs")
        self.a_quit = A("&Quit", self.close, QKeySequence.StandardKey.Quit, name="quit")
        from .library import Importer, choose_root
        self.importer = Importer(self)
        self.library_dialog = None
        self.a_import = A("&Import drive…", self.importer.ask, "Ctrl+I",
                          "Copy the walks and photos on the rig's drive into the library "
                          "(checked, never writing to the drive), then open them", "importDrive")
        self.a_library = A("&Library…", self.show_library, "Ctrl+Shift+L",
                           "The walks kept on this machine: search, open", "library")
        self.a_library_root = A("Library fol&der…", lambda: choose_root(self), None,
                                "Where imported walks are kept", "libraryFolder")
        self.ex = {
            "route_png": A("Route as PNG…", lambda: self.ask_export("route_png"), name="exportRoutePng"),
            "route_svg": A("Route as SVG…", lambda: self.ask_export("route_svg"), name="exportRouteSvg"),
            "composite_png": A("Composite shown (full resolution PNG)…",
                               lambda: self.ask_export("composite_png"), name="exportComposite"),
            "csv": A("Decoded CSV…", lambda: self.ask_export("csv"), name="exportCsv"),
            "tagged": A("Tagged copies of the photos…", lambda: self.ask_export("tagged"),
                        name="exportTagged"),
            "hugin": A("Hugin project of the viewpoint shown…", lambda: self.ask_export("hugin"),
                       name="exportHugin"),
            "report": A("Inspection record (PDF)…", lambda: self.ask_export("report"),
                        "Ctrl+Shift+P", "The record as a PDF: site, inspector, the numbered "
                        "route, every composite with its photos, problems", name="exportReport"),
        }
        self.a_record = A("Inspection &record…", lambda: self.record.edit(), "Ctrl+E",
                          "The site, inspector and notes of the record, and a note on the "
                          "selected viewpoint (the Record panel)", "editRecord")
        self.a_print = A("&Print record…", self.ask_print, QKeySequence.StandardKey.Print,
                         "Print the inspection record, with a preview", "printReport")
        self.a_report_arrow = A("Record: print the selected viewpoint's arrow", None, None,
                                "The route in the record carries the arrow of the viewpoint "
                                "selected now", "reportArrow", checkable=True)
        self.a_report_full = A("Record: list every setting", None, None,
                               "Appendix B lists every setting, not only those changed from "
                               "the preset", "reportFullSettings", checkable=True)
        self.a_report_arrow.setChecked(prefs.get("report/arrow", "false") == "true")
        self.a_report_full.setChecked(prefs.get("report/full_settings", "false") == "true")
        self.a_report_arrow.toggled.connect(
            lambda on: prefs.put("report/arrow", "true" if on else "false"))
        self.a_report_full.toggled.connect(
            lambda on: prefs.put("report/full_settings", "true" if on else "false"))
        self.a_undo = self.doc.undo_stack.createUndoAction(self, "&Undo")
        self.a_undo.setShortcut(QKeySequence.StandardKey.Undo)
        self.a_redo = self.doc.undo_stack.createRedoAction(self, "&Redo")
        self.a_redo.setShortcuts([QKeySequence("Ctrl+Shift+Z"), QKeySequence("Ctrl+Y")])
        self.a_undo.setObjectName("undo")
        self.a_redo.setObjectName("redo")
        self.addAction(self.a_undo)
        self.addAction(self.a_redo)
        self.a_fit = A("&Fit route", self.route.fit, ["F", "Ctrl+0"], "Show the whole route", "fit")
        self.a_zoom_in = A("Zoom &in", lambda: self.route.zoom(1.25), QKeySequence.StandardKey.ZoomIn,
                           name="zoomIn")
        self.a_zoom_out = A("Zoom &out", lambda: self.route.zoom(0.8), QKeySequence.StandardKey.ZoomOut,
                            name="zoomOut")
        self.a_next = A("&Next viewpoint", lambda: self.doc.step_viewpoint(1), ["N", "]"],
                        "Show the next visible viewpoint's composite", "nextViewpoint")
        self.a_prev = A("&Previous viewpoint", lambda: self.doc.step_viewpoint(-1), ["P", "["],
                        "Show the previous visible viewpoint's composite", "previousViewpoint")
        self.a_dark = A("&Dark palette", self.set_dark, "Ctrl+Shift+D", name="dark",
                        checkable=True)
        self.a_plan = A("&Load floor plan…", self.ask_plan, None,
                        "Show a building plan image under the route", "loadPlan")
        self.a_align = A("&Align floor plan", self.route.begin_alignment, "Ctrl+L",
                         "Click where the walk started on the plan, then drag a second point",
                         "alignPlan")
        self.a_unplan = A("&Remove floor plan", self.doc.remove_plan, name="removePlan")
        self.a_offset = A("&Clock offset…", self.ask_offset, None,
                          "Correct the camera clock: this photo was taken at …, with a "
                          "preview of what then matches", "clockOffset")
        self.presets = {
            "default": A("Preset: &Default", lambda: self.apply_preset("default"), None,
                         "SIMS's defaults: what measured best (the adaptive heading, swing "
                         "strides, the gyro bias and the step levels found from the walk)",
                         "presetDefault", checkable=True),
            "thesis": A("Preset: &Thesis", lambda: self.apply_preset("thesis"), None,
                        "The thesis's own constants (Kalman heading, unit strides, the "
                        "−5.2 °/s gyro offset, fixed step thresholds)", "presetThesis",
                        checkable=True)}
        # a choice for the next walk alone, said each time: a switch left on carried the
        # settings into every later walk unannounced (a default of one's own is "Make
        # these settings the default")
        self.a_keep = A("&Keep these settings for the next walk", None, None,
                        "The next walk opened starts with the settings in use now (once; "
                        "otherwise every walk starts with the default ones, and a session "
                        "always brings its own)", "keepSettings", checkable=True)
        self.a_make_default = A("Make these settings the &default", self.make_default, None,
                                "Every walk opened anew starts with the settings in use now",
                                "makeDefaultSettings")
        self.a_forget_default = A("Back to SIMS's default settings", self.forget_default,
                                  None, "Walks opened anew start with SIMS's own defaults",
                                  "forgetDefaultSettings")
        self.a_reset_layout = A("&Reset layout", self.reset_layout, None,
                                "Every panel back where it was at first, the window sized "
                                "to the screen", "resetLayout")
        self.a_about = A("&About SIMS", self.about, name="about")
        self.a_handbook = A("&Handbook", self.show_handbook, "F1",
                            "The user's guide: the tour of the window, with its pictures",
                            "handbook")
        self.a_keys = A("&Keyboard shortcuts", self.shortcuts_help, "Ctrl+F1", name="shortcuts")

        mb = self.menuBar()
        f = mb.addMenu("&File")
        for a in (self.a_import, self.a_library, self.a_open, self.a_open_folder,
                  self.a_photos):
            f.addAction(a)
        self.recent_menu = f.addMenu("Open &recent")
        self.recent_menu.setObjectName("recentMenu")
        f.addAction(self.a_library_root)
        f.addSeparator()
        f.addAction(self.a_save)
        f.addAction(self.a_save_as)
        f.addSeparator()
        em = f.addMenu("&Export")
        for k in exports.KINDS:
            em.addAction(self.ex[k])
        f.addAction(self.a_print)
        ro = f.addMenu("Record &options")
        ro.addAction(self.a_report_arrow)
        ro.addAction(self.a_report_full)
        f.addSeparator()
        f.addAction(self.a_quit)
        e = mb.addMenu("&Edit")
        e.addAction(self.a_undo)
        e.addAction(self.a_redo)
        e.addSeparator()
        e.addAction(self.a_record)
        v = mb.addMenu("&View")
        for a in (self.a_fit, self.a_zoom_in, self.a_zoom_out):
            v.addAction(a)
        v.addSeparator()
        v.addAction(self.a_next)
        v.addAction(self.a_prev)
        v.addSeparator()
        for d in self.docks.values():
            v.addAction(d.toggleViewAction())
        v.addAction(self.replay_bar.toggleViewAction())
        v.addSeparator()
        v.addAction(self.a_dark)
        v.addAction(self.a_reset_layout)
        ph = mb.addMenu("&Photos")
        ph.addAction(self.a_photos)
        ph.addAction(self.a_offset)
        pl = mb.addMenu("Floor &plan")
        for a in (self.a_plan, self.a_align, self.a_unplan):
            pl.addAction(a)
        op = pl.addMenu("Plan &opacity")
        for pct in (25, 50, 60, 75, 100):
            op.addAction(f"{pct} %", lambda p=pct: self.doc.set_plan_opacity(p / 100))
        st = mb.addMenu("&Settings")
        st.setObjectName("settingsMenu")
        for a in self.presets.values():
            st.addAction(a)
        st.addSeparator()
        st.addAction(self.a_keep)
        st.addAction(self.a_make_default)
        st.addAction(self.a_forget_default)
        h = mb.addMenu("&Help")
        h.addAction(self.a_handbook)
        h.addAction(self.a_keys)
        h.addAction(self.a_about)

        # the toolbar's words short (the menus' stay whole): on a small screen or at scale 2
        # every button stays on the bar, none in its overflow
        for a, short in ((self.a_save, "Save"), (self.a_fit, "Fit"),
                         (self.a_prev, "◀ Viewpoint"), (self.a_next, "Viewpoint ▶"),
                         (self.a_plan, "Plan…"), (self.a_align, "Align")):
            a.setIconText(short)
        tb = QToolBar("Main", self)
        tb.setObjectName("mainToolbar")
        self.addToolBar(tb)
        for a in (self.a_open, self.a_save, self.a_fit, self.a_prev, self.a_next):
            tb.addAction(a)
        tb.addSeparator()
        tb.addWidget(QLabel(" Heading: "))
        from sims_core.settings import METHOD_WORDS
        from .choice_box import ChoiceBox
        self.method = ChoiceBox()
        self.method.setObjectName("methodCombo")
        self.method.set_choices(list(METHODS), METHOD_WORDS)
        self.method.setToolTip("The heading method (§6.3); the route is recomputed")
        self.method.setAccessibleName("Heading method")
        self.method.setCurrentText(self.doc.settings.method)
        self.method.currentIndexChanged.connect(
            lambda _i: self._method_chosen(self.method.currentText()))
        tb.addWidget(self.method)
        tb.addSeparator()
        # the toolbar's Undo and Redo keep their words ("Undo", "Redo") and their width;
        # what they would undo is in their tooltips (the Edit menu's say it in full)
        self.tb_undo = QAction("Undo", self)
        self.tb_undo.setObjectName("toolbarUndo")
        self.tb_redo = QAction("Redo", self)
        self.tb_redo.setObjectName("toolbarRedo")
        stack = self.doc.undo_stack
        self.tb_undo.triggered.connect(stack.undo)
        self.tb_redo.triggered.connect(stack.redo)

        def follow(*_):
            try:
                self._follow_undo(stack)
            except RuntimeError:          # the window is being taken down
                pass

        stack.indexChanged.connect(follow)
        stack.cleanChanged.connect(follow)
        follow()
        tb.addAction(self.tb_undo)
        tb.addAction(self.tb_redo)
        # the floor plan's buttons on a bar of their own: beside the main one on a wide
        # window, on a row of their own below it where both do not fit (`fit_screen`)
        self.plan_bar = QToolBar("Floor plan", self)
        self.plan_bar.setObjectName("planToolbar")
        self.addToolBar(self.plan_bar)
        self.plan_bar.addAction(self.a_plan)
        self.plan_bar.addAction(self.a_align)
        self._recent()

    def _follow_undo(self, stack):
        """The toolbar's Undo and Redo: enabled as the stack allows, the step in the tip."""
        self.tb_undo.setEnabled(stack.canUndo())
        self.tb_redo.setEnabled(stack.canRedo())
        self.tb_undo.setToolTip(f"Undo {stack.undoText()} (Ctrl+Z)" if stack.canUndo()
                                else "Nothing to undo")
        self.tb_redo.setToolTip(f"Redo {stack.redoText()} (Ctrl+Shift+Z)"
                                if stack.canRedo() else "Nothing to redo")

    def _actions_state(self):
        has = self.doc.processed is not None
        for a in (self.a_save, self.a_save_as, self.a_photos, self.a_plan, self.a_offset,
                  self.ex["route_png"], self.ex["route_svg"], self.ex["csv"], self.ex["report"],
                  self.a_print):
            a.setEnabled(has)
        shown = self.doc.shown is not None
        self.ex["composite_png"].setEnabled(shown)
        self.ex["hugin"].setEnabled(shown)
        self.ex["tagged"].setEnabled(self.doc.match is not None)
        self.a_align.setEnabled(self.doc.plan is not None)
        self.a_unplan.setEnabled(self.doc.plan is not None)

    # --- document → window ----------------------------------------------------------------
    def _loaded(self):
        if self.progress is not None:
            self.progress.reset()
            self.progress = None
        self._title()
        self._summary()
        self._settings()
        self._actions_state()
        path = self.doc.session_path
        opened, self._opened_path = getattr(self, "_opened_path", None), None
        if not path and self.doc.log_path:
            # what the user opened (a drive, a folder) if this walk came from it, else the
            # log itself; never a path that was refused
            log = os.path.abspath(self.doc.log_path)
            mine = opened and (log == os.path.abspath(opened)
                               or log.startswith(os.path.abspath(opened) + os.sep))
            path = opened if mine else self.doc.log_path
        if path:            # written to disk a turn later, out of the walk's first paint
            self.doc.later(lambda: self._remember(path), 50)
        note, self._settings_note = getattr(self, "_settings_note", None), None
        photos_note, self._photos_note = getattr(self, "_photos_note", None), None
        note = "; ".join(n for n in (note, photos_note) if n)
        if note:
            self.statusBar().showMessage(note, 20000)

    def _remember(self, path):
        prefs.add_recent(path)
        self._recent()

    def _title(self, *_):
        """'SIMS — walk', with ' *' while there is work a session has not kept."""
        mark = " *" if self.doc.modified else ""
        self.setWindowTitle(f"SIMS — {self.doc.name}{mark}" if self.doc.name else "SIMS")

    def maybe_save(self, doing: str) -> bool:
        """Before closing, opening another walk or going live: work a session has not kept
        is saved, discarded or the action cancelled, as the user says. A script's window
        (quiet) goes on: its close discards, as SPEC §3.1 says."""
        if not self.doc.modified or self.quiet:
            return True
        what = self.doc.changes() or ["changes"]
        words = what[0] if len(what) == 1 else ", ".join(what[:-1]) + " and " + what[-1]
        box = QMessageBox(QMessageBox.Icon.Question, "SIMS — unsaved changes",
                          f"{self.doc.name} has changes no session keeps yet ({words}). "
                          f"Save them before {doing}?", QMessageBox.StandardButton.Save
                          | QMessageBox.StandardButton.Discard
                          | QMessageBox.StandardButton.Cancel, self)
        box.setObjectName("saveChangesBox")
        box.setDefaultButton(QMessageBox.StandardButton.Save)
        answer = box.exec()
        if answer == QMessageBox.StandardButton.Cancel:
            return False
        if answer == QMessageBox.StandardButton.Save:
            return self.save() is not None
        return True

    def _summary(self):
        self.summary.setText(self.doc.summary())
        self._actions_state()

    def _settings(self):
        self.method.blockSignals(True)
        self.method.setCurrentText(self.doc.settings.method)
        self.method.blockSignals(False)
        self._preset_shown()

    def _preset_shown(self):
        """The Settings menu's tick and the status bar's word on the preset in force."""
        s = self.doc.settings
        name = preset_of(s.replace(**{k: getattr(Settings(), k) for k in PHOTO_SETTINGS}))
        for k, a in self.presets.items():
            a.setChecked(k == name)
        if name is not None:
            self.preset_label.setText(f"Settings: {name}")
            self.preset_label.setToolTip(f"The {name} preset (Settings menu)")
            return
        near = nearest_preset(s)
        diff = {k: v for k, v in differences(s, near).items() if k not in PHOTO_SETTINGS}
        self.preset_label.setText(f"Settings: {near}, {len(diff)} changed")
        self.preset_label.setToolTip(f"Changed from the {near} preset: " + ", ".join(
            f"{k} = {v}" for k, v in diff.items()))

    def problem_action(self, p):
        """A Problems row activated: go where it is put right."""
        kind = p.kind
        if kind in ("clock offset", "unmatched photo", "unmatched snapshot"):
            dlg = self.ask_offset()
            if dlg is not None and kind == "unmatched photo":
                names = [ph.name for ph in dlg.photos]
                if p.subject in names:
                    dlg.photo.setCurrentIndex(names.index(p.subject))
        elif kind == "photos":
            self.ask_photos()
        elif kind == "route correction":
            self.docks["constraints"].show()
            self.docks["constraints"].raise_()
        elif kind == "reference":
            self.docks["reference"].show()
            self.docks["reference"].raise_()
        else:
            self.statusBar().showMessage(f"{kind}: {p.subject + ': ' if p.subject else ''}"
                                         f"{p.text}", 20000)

    # --- the settings a walk starts with ----------------------------------------------------
    def default_settings(self) -> Settings:
        """The settings a walk opened anew starts with: the user's own default (Settings ▸
        Make these settings the default), else SIMS's."""
        import json
        raw = prefs.get("settings/default", "")
        if raw:
            try:
                return Settings.from_dict(json.loads(str(raw)))
            except (ValueError, SimsError):
                pass        # one saved by another SIMS: SIMS's own
        return Settings()

    def make_default(self):
        import json
        d = self.doc.settings.replace(photo_offset_s="auto").to_dict()
        prefs.put("settings/default", json.dumps(d))
        self.statusBar().showMessage("These settings are now the default for walks opened "
                                     "anew", 8000)

    def forget_default(self):
        prefs.put("settings/default", "")
        self.statusBar().showMessage("Walks opened anew start with SIMS's default settings",
                                     8000)

    def _open_walk(self, log, photos):
        """Open a walk anew (not a session): with the default settings, or those in use
        when the user keeps them for the next walk (Settings ▸ Keep…); a walk's own
        settings live in its session."""
        settings = None                      # the ones in use, offset estimated afresh
        differ = self.doc.walk is not None and self.default_settings().replace(
            photo_offset_s="auto") != self.doc.settings.replace(photo_offset_s="auto")
        if self.doc.walk is not None and not self.a_keep.isChecked():
            settings = self.default_settings()
            if differ:
                self._settings_note = ("This walk starts with the default settings; the "
                                       "ones tuned on the last walk are kept in its session "
                                       "(Settings ▸ Keep these settings for the next walk "
                                       "carries them over)")
        elif self.doc.walk is not None:
            self.a_keep.setChecked(False)    # for this walk only
            if differ:
                self._settings_note = ("This walk starts with the settings of the last one "
                                       "(kept, as asked: the next walk starts with the "
                                       "default ones again)")
        if photos is None:
            photos = prefs.photos_for(log)
            if photos:
                self._photos_note = (f"Photos from {photos}, the folder chosen for this "
                                     f"walk before (Photos ▸ Open photo folder changes it)")
        return self.doc.open(log, photos, settings)

    def apply_preset(self, name: str):
        """Settings ▸ Preset: every processing setting of `name` (one undoable step; the
        photos' clock offset and sensor size stay, they belong to the walk's camera)."""
        try:
            self.doc.apply_preset(name)
        except SimsError as e:
            self.show_error(str(e))
        self._preset_shown()

    def _method_chosen(self, m):
        if self.doc.walk is None:
            return
        try:
            self.doc.set_setting("method", m)
        except SimsError as e:
            self.show_error(str(e))

    def _progress(self, i, n, text):
        if self.quiet:
            return
        if self.progress is None:
            self.progress = QProgressDialog(text, "Cancel", 0, n, self)
            self.progress.setObjectName("importProgress")
            self.progress.setWindowTitle(getattr(self, "_progress_title", "SIMS — opening"))
            self.progress.setMinimumDuration(400)
            self.progress.setWindowModality(Qt.WindowModality.WindowModal)
            self.progress.canceled.connect(self._cancel_open)
        # the value last: a window-modal dialog's setValue processes events, in which the
        # opening may end and take the dialog away (self.progress is None after it)
        dialog = self.progress
        dialog.setMaximum(n)
        dialog.setLabelText(text)
        dialog.setValue(i)

    def _end_progress(self):
        if self.progress is not None:
            self.progress.reset()
            self.progress = None
        self._progress_title = "SIMS — opening"

    def _library_site(self):
        from sims_core import library
        folder = library.walk_folder_of(self.doc.log_path)
        if folder is None:
            return
        try:
            library.set_site(folder, self.doc.record.get("site", ""))
        except SimsError as e:
            self.statusBar().showMessage(str(e), 10000)
        if self.library_dialog is not None and self.library_dialog.isVisible():
            self.library_dialog.refresh()

    def show_library(self):
        """File ▸ Library: the walks kept on this machine (a window of its own)."""
        from .library import LibraryDialog
        if self.library_dialog is None:
            self.library_dialog = LibraryDialog(self)
        else:
            self.library_dialog.refresh()
        self.library_dialog.show()
        self.library_dialog.raise_()
        self.library_dialog.search.setFocus()
        return self.library_dialog

    def _cancel_open(self):
        task, self._discovering = getattr(self, "_discovering", None), None
        if task is not None:
            task.cancel()
        self.doc.cancel_open()
        self.progress = None
        self.statusBar().showMessage("Opening cancelled", 5000)

    def show_error(self, message: str):
        self.messages.append(message)
        if self.progress is not None:
            self.progress.reset()
            self.progress = None
        self.statusBar().showMessage(message, 20000)
        if self.quiet:
            return
        box = QMessageBox(QMessageBox.Icon.Warning, "SIMS", message, QMessageBox.StandardButton.Ok,
                          self)
        box.setObjectName("errorBox")
        box.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        box.open()

    # --- opening --------------------------------------------------------------------------
    def open_path(self, path: str, photos: str | None = None, choose=None):
        """Open what the user pointed at: a session, a folder (USB drive), a log or CSV.
        `choose(logs)` picks one when a folder holds several (default: ask)."""
        path = os.fspath(path)
        before = getattr(self, "_opened_path", None)
        try:
            if not os.path.exists(path):
                raise SimsError(f"{path}: no such file or folder")
            if self.doc.live is not None and not self._stop_stream_to_open(path):
                return None
            if not self.maybe_save(f"opening {os.path.basename(path.rstrip(os.sep))}"):
                return None
            self._opened_path = path
            self.route.cancel_alignment()
            if os.path.isfile(path) and (discover.is_session(path)
                                         or path.endswith(session.ENDING)):
                task = self.open_session(path)
                if task is None:                # refused: not a recent file to offer
                    self._opened_path = before
                return task
            if os.path.isdir(path):
                # a walk's folder is looked through at once; a drive of thousands of
                # folders, which takes seconds, in the background with progress and cancel,
                # never stalling the window
                import time
                t0 = time.monotonic()

                class _Long(Exception):
                    pass

                def budget():
                    if time.monotonic() - t0 > DISCOVER_INLINE_S:
                        raise _Long()
                try:
                    found = discover.discover(path, check=budget)
                except _Long:
                    found = None
                if found is not None:
                    return self._open_found(found, path, photos, choose)
                self._discovering = self.doc.run(
                    discover.discover_job, path,
                    done=lambda found: self._open_found(found, path, photos, choose),
                    name=f"looking for walks in {path}", progress=self._progress,
                    cancelled=lambda: setattr(self, "_discovering", None))
                return self._discovering
            else:
                log = path
                if photos is None:
                    photos = discover.photos_beside(log)
            return self._open_walk(log, photos)
        except SimsError as e:
            self._opened_path = before
            self.show_error(str(e))
            return None

    def _stop_stream_to_open(self, path) -> bool:
        """Opening another walk while the rig streams: the stream would replace it at its
        next redraw. Ask to stop it first (a script, quiet, is refused with a message)."""
        if self.quiet:
            raise SimsError(f"{path}: the rig is streaming into this window; disconnect "
                            f"(Live ▸ Disconnect) before opening another walk")
        answer = QMessageBox.question(
            self, "SIMS — streaming",
            f"The rig is streaming into this window. Stop the stream (its capture is kept) "
            f"and open {os.path.basename(path)}?")
        if answer != QMessageBox.StandardButton.Yes:
            return False
        self.live_panel.disconnect()
        return True

    def _open_found(self, found, path, photos, choose):
        self._discovering = None
        try:
            if not found.logs:
                raise SimsError(f"{path}: no walk log (.dat or walk CSV) in this folder or "
                                f"the {discover.MAX_DEPTH} levels below it")
            log = found.logs[0]
            if len(found.logs) > 1:
                log = (choose or self._choose_log)(found.logs, path)
                if log is None:
                    return None
            if photos is None:
                # the photos beside the chosen log first (a folder of two walks, each with
                # its photos/), then the likeliest folder of the drive
                photos = discover.photos_beside(log) or found.photos
            return self._open_walk(log, photos)
        except SimsError as e:
            self.show_error(str(e))
            return None

    def _choose_log(self, logs, folder):
        labels = [os.path.relpath(p, folder) for p in logs]
        if self.quiet:
            return logs[0]
        item, ok = QInputDialog.getItem(self, "SIMS — several walks",
                                        f"{folder} holds {len(logs)} walk logs. Open which?",
                                        labels, 0, False)
        return logs[labels.index(item)] if ok else None

    def open_session(self, path: str, located: dict | None = None, locate=None):
        """Open a saved session. When a file it names has moved, Locate… asks where it is
        now (`locate(what, missing_path)` instead of the dialog: a path, or None)."""
        try:
            s = session.read(path, located)
        except session.MissingFile as e:
            where = self._locate(e, locate)
            if where is None:
                self.show_error(str(e))
                return None
            return self.open_session(path, {**(located or {}), e.what: where}, locate)
        except SimsError as e:
            self.show_error(str(e))
            return None
        sel = s.view.get("selected_viewpoint", -1)

        def then(doc, sel=sel):
            if isinstance(sel, int) and 0 <= sel < len(doc.marker_cats):
                doc.select_viewpoint(sel)
            if s.notes:
                self.statusBar().showMessage("Session: " + "; ".join(s.notes), 20000)
            self.categories._refresh()
            self.composite._categories()
            self.composite.border.setChecked(doc.border)
        return self.doc.open(s.log, s.photos, s.settings,
                             after=lambda doc: session.restore(doc, s), then=then)

    def _locate(self, e, locate=None) -> str | None:
        """Where the session's missing file is now: asked (Locate… or Cancel)."""
        if locate is not None:
            return locate(e.what, e.path)
        if self.quiet:
            return None
        if not self._ask("SIMS — a file has moved",
                         f"{e}\n\nLocate the {e.what} to open the session with it (a walk "
                         f"log must be the very file saved: its checksum is checked).",
                         "Locate…", "locateBox"):
            return None
        start = os.path.dirname(e.path)
        start = start if os.path.isdir(start) else self._last_dir()
        if e.what == "walk log":
            p, _ = QFileDialog.getOpenFileName(self, f"Locate {os.path.basename(e.path)}",
                                               start, LOG_FILTER)
        elif e.what == "floor plan":
            p, _ = QFileDialog.getOpenFileName(self, f"Locate {os.path.basename(e.path)}",
                                               start, "Images (*.png *.jpg *.jpeg *.bmp)")
        else:
            p = QFileDialog.getExistingDirectory(self, f"Locate the {e.what}", start)
        return p or None

    def ask_open(self):
        path, _ = QFileDialog.getOpenFileName(self, "Open a walk", self._last_dir(), LOG_FILTER)
        if path:
            self._remember_dir(path)
            self.open_path(path)

    def ask_open_folder(self):
        path = QFileDialog.getExistingDirectory(self, "Open a walk folder or USB drive",
                                                self._last_dir())
        if path:
            self._remember_dir(path)
            self.open_path(path)

    def ask_photos(self):
        if self.doc.walk is None:
            return
        path = QFileDialog.getExistingDirectory(self, "The walk's photos", self._last_dir())
        if path:
            self.open_photos(path)
        return path or None

    def open_photos(self, folder: str):
        """The walk's photos from `folder`; remembered for this walk, so that opening it
        again (a capture from Open recent) brings them back."""
        try:
            task = self.doc.open(self.doc.log_path, folder)     # its own clock offset
        except SimsError as e:
            self.show_error(str(e))
            return None
        if self.doc.log_path and not discover.photos_beside(self.doc.log_path):
            prefs.set_photos_for(self.doc.log_path, folder)
        return task

    def _last_dir(self):
        return str(prefs.get("paths/last", os.path.expanduser("~")))

    def _remember_dir(self, path):
        prefs.put("paths/last", os.path.dirname(os.path.abspath(path))
                  if os.path.isfile(path) else path)

    def _recent(self):
        self.recent_menu.clear()
        items = prefs.recent()
        for p in items:
            a = self.recent_menu.addAction(p)
            a.triggered.connect(lambda _=False, p=p: self.open_path(p))
        self.recent_menu.setEnabled(bool(items))

    def dragEnterEvent(self, ev):
        if ev.mimeData().hasUrls() and any(u.isLocalFile() for u in ev.mimeData().urls()):
            ev.acceptProposedAction()

    def dropEvent(self, ev):
        """A drive dropped (a mount point: the rig's USB drive, a card) is imported into
        the library; any other folder or file opens where it is."""
        for u in ev.mimeData().urls():
            if u.isLocalFile():
                path = u.toLocalFile()
                if os.path.isdir(path) and os.path.ismount(path):
                    self.importer.start(path)
                else:
                    self.open_path(path)
                ev.acceptProposedAction()
                return

    # --- sessions -------------------------------------------------------------------------
    def save(self):
        if self.doc.session_path:
            return self.save_session(self.doc.session_path)
        return self.save_as()

    def save_as(self):
        if self.doc.walk is None:
            return None
        start = os.path.join(self._last_dir(), f"{self.doc.name or 'walk'}{session.ENDING}")
        path, _ = QFileDialog.getSaveFileName(self, "Save session", start,
                                              "SIMS sessions (*.sims.json)")
        if path:
            if not path.endswith(".json"):
                path += session.ENDING
            return self.save_session(path)
        return None

    def save_session(self, path: str):
        try:
            session.save(self.doc, path)
        except SimsError as e:
            self.show_error(str(e))
            return None
        prefs.add_recent(path)
        self._recent()
        self.statusBar().showMessage(f"Session saved to {path}", 8000)
        return path

    # --- exports --------------------------------------------------------------------------
    _EX_FILTERS = {"route_png": ("route.png", "PNG images (*.png)"),
                   "route_svg": ("route.svg", "SVG images (*.svg)"),
                   "composite_png": ("composite.png", "PNG images (*.png)"),
                   "csv": ("walk.csv", "CSV (*.csv)"),
                   "hugin": ("viewpoint.pto", "Hugin projects (*.pto)"),
                   "report": ("report.pdf", "PDF (*.pdf)")}

    def ask_export(self, kind: str):
        if kind == "report" and not self._confirm_report():
            return
        if kind == "tagged":
            path = QFileDialog.getExistingDirectory(self, "Folder for the tagged copies",
                                                    self._last_dir())
        else:
            name, filt = self._EX_FILTERS[kind]
            where = self._last_dir()
            if kind == "composite_png" and self.doc.shown is not None:
                name = f"viewpoint-{self.doc.shown.viewpoint + 1}.png"
            if kind == "report":        # the record: site-date.pdf among the documents,
                name = report.record_name(self.doc)        # never on the rig's drive
                where = str(prefs.get("paths/reports", report.documents_dir()))
                if not os.path.isdir(where) or self._on_walk_drive(where):
                    where = report.documents_dir()
            path, _ = QFileDialog.getSaveFileName(self, "Export", os.path.join(where, name),
                                                  filt)
        if path:
            self.export(kind, path)

    def _on_walk_drive(self, folder: str) -> bool:
        """Whether `folder` is on the drive (file system) the open walk's log is read from,
        when that is not the one the user's documents are on (a USB drive, a card)."""
        if self.doc.log_path is None:
            return False
        try:
            walk_dev = os.stat(os.path.dirname(os.path.abspath(self.doc.log_path))).st_dev
            return os.stat(folder).st_dev == walk_dev and \
                os.stat(report.documents_dir()).st_dev != walk_dev
        except OSError:
            return False

    def report_options(self) -> "report.Options":
        return report.Options(arrow=self.a_report_arrow.isChecked(),
                              full_settings=self.a_report_full.isChecked())

    def ask_print(self):
        """File ▸ Print record: the composites made in the background, then the preview."""
        if self.doc.processed is None or not self._confirm_report():
            return
        try:
            report.print_report(self.doc, self, report_options=self.report_options(),
                                shown=self._print_shown)
        except SimsError as e:
            self.show_error(str(e))

    def _print_shown(self, dlg):
        self.print_preview = dlg        # for a test to see (and close) it

    def _offer_open(self, path: str):
        """'Saved to …' with Open and Show folder (not asked of a script's window)."""
        self.statusBar().showMessage(f"Record saved to {path}", 10000)
        if self.quiet:
            return
        from PySide6.QtCore import QUrl
        from PySide6.QtGui import QDesktopServices
        box = QMessageBox(QMessageBox.Icon.Information, "SIMS — record saved",
                          f"The inspection record is saved as\n{path}",
                          QMessageBox.StandardButton.Close, self)
        box.setObjectName("recordSavedBox")
        opn = box.addButton("Open", QMessageBox.ButtonRole.AcceptRole)
        folder = box.addButton("Show folder", QMessageBox.ButtonRole.ActionRole)

        def clicked(b):
            if b is opn:
                QDesktopServices.openUrl(QUrl.fromLocalFile(path))
            elif b is folder:
                QDesktopServices.openUrl(QUrl.fromLocalFile(os.path.dirname(path)))
        box.buttonClicked.connect(clicked)
        box.finished.connect(box.deleteLater)
        box.open()

    def _confirm_report(self) -> bool:
        """A report of more than `report.CONFIRM_VIEWPOINTS` viewpoints is asked about
        first: it runs to a page or more a viewpoint, each with its composite."""
        if self.doc.processed is None or self.quiet:
            return True
        k = int(self.doc.categories_shown().sum())
        if k <= report.CONFIRM_VIEWPOINTS:
            return True
        each = " with its composite" if self.doc.match is not None else ""
        return self._ask("SIMS — a long report",
                         f"The report will hold {k:,} viewpoints, a page or more each{each}. "
                         f"It is made in the background, with progress and Cancel.\n\n"
                         f"To narrow it, untick categories in the Categories panel: the "
                         f"report covers the viewpoints of the categories shown.",
                         "Make the report", "longReportBox")

    def _ask(self, title: str, text: str, action: str, name: str) -> bool:
        """A question with one action and Cancel (the action the default); whether the
        action was chosen."""
        box = QMessageBox(QMessageBox.Icon.Question, title, text,
                          QMessageBox.StandardButton.Cancel, self)
        box.setObjectName(name)
        go = box.addButton(action, QMessageBox.ButtonRole.AcceptRole)
        box.setDefaultButton(go)
        box.exec()
        return box.clickedButton() is go

    def export(self, kind: str, path: str, done=None):
        """Export one kind (exports.KINDS) to path; messages go to the user."""
        def finished(result, kind=kind):
            where = result[0] if isinstance(result, tuple) else result
            msg = f"Exported to {where}"
            if kind == "tagged":
                msg = f"{result[1]} tagged copies written to {result[0]}"
                problems = list(result[2])
                if len(problems) == 1:
                    self.show_error(problems[0])
                elif problems:            # one box, not one per photo
                    shown = "\n".join(problems[:10])
                    more = f"\n… and {len(problems) - 10} more" if len(problems) > 10 else ""
                    self.show_error(f"{len(problems)} tagged copies failed:\n{shown}{more}")
            self.statusBar().showMessage(msg, 10000)
            if done is not None:
                done(result)
        try:
            if kind == "route_png":
                finished(exports.route_png(self.doc, self.route, path))
            elif kind == "route_svg":
                finished(exports.route_svg(self.doc, self.route, path))
            elif kind == "hugin":
                finished(exports.hugin(self.doc, path))
            elif kind == "composite_png":
                exports.composite_png(self.doc, path, finished)
            elif kind == "csv":
                exports.csv(self.doc, path, finished)
            elif kind == "tagged":
                exports.tagged(self.doc, path, finished)
            elif kind == "report":
                def saved(result, finished=finished):
                    prefs.put("paths/reports", os.path.dirname(os.path.abspath(result)))
                    finished(result)
                    self._offer_open(result)
                report.export(self.doc, path, saved, report_options=self.report_options())
            else:
                raise SimsError(f"unknown export {kind!r}")
        except SimsError as e:
            self.show_error(str(e))

    # --- photos and plan ------------------------------------------------------------------
    def ask_offset(self, dialog_done=None):
        """Photos ▸ Clock offset: "this photo was taken at …" with a preview of what then
        matches (app.clock_dialog); without photos, the offset in seconds."""
        if self.doc.walk is None:
            return
        if self.doc.match is None or not self.doc.match.photos:
            cur = self.doc.settings.photo_offset_s
            text, ok = QInputDialog.getText(self, "SIMS — clock offset",
                                            "Camera clock minus rig clock, in seconds (or "
                                            "'auto' to estimate it from the photo times):",
                                            text=str(cur))
            if ok:
                self._set_offset(text.strip())
            return
        from .clock_dialog import ClockDialog
        dlg = ClockDialog(self.doc, self)
        self.clock_dialog = dlg            # for a test to drive

        def finished(result):
            if result == QDialog.DialogCode.Accepted and dlg.chosen is not None:
                self._set_offset(dlg.chosen)
            dlg.deleteLater()
            if dialog_done is not None:
                dialog_done(result)
        dlg.finished.connect(finished)
        dlg.open()
        return dlg

    def _set_offset(self, value):
        try:
            self.doc.set_setting("photo_offset_s", value)
        except SimsError as e:
            self.show_error(str(e))

    def ask_plan(self):
        path, _ = QFileDialog.getOpenFileName(self, "Floor plan image", self._last_dir(),
                                              "Images (*.png *.jpg *.jpeg *.bmp *.tif *.tiff "
                                              "*.gif);;All files (*)")
        if path:
            self.doc.load_plan(path)
            self.statusBar().showMessage("Floor plan loaded: Floor plan ▸ Align (Ctrl+L) to "
                                         "place it under the route", 15000)

    # --- polish ---------------------------------------------------------------------------
    def set_dark(self, dark: bool):
        dark = bool(dark)
        self.a_dark.setChecked(dark)
        apply_palette(QApplication.instance(), dark)
        self.route.set_dark(dark)
        for view in (self.signals, self.headings, self.sweeps, self.coverage):
            view.set_dark(dark)
        prefs.put("view/dark", "true" if dark else "false")

    def about(self):
        QMessageBox.about(self, "About SIMS",
                          f"<h3>SIMS {__version__}</h3><p>Spatial Image Management System: "
                          f"maps where indoor photos were taken, and which way they looked, "
                          f"from a wearable sensor rig's walk log.</p><p>The system of the "
                          f"thesis <i>Sensor-Enhanced Imaging</i>. Originals are never "
                          f"altered.</p>")

    def show_handbook(self):
        """Help ▸ Handbook (F1): the user's guide, in a window of its own."""
        from .handbook import Handbook
        if getattr(self, "handbook", None) is None:
            self.handbook = Handbook(self)
            from . import a11y
            a11y.fill(self.handbook)
        self.handbook.show()
        self.handbook.raise_()
        return self.handbook

    def shortcuts_help(self):
        rows = [(a.text().replace("&", ""), ", ".join(s.toString(QKeySequence.SequenceFormat.NativeText)
                                                       for s in a.shortcuts()))
                for a in (self.a_open, self.a_open_folder, self.a_save, self.a_undo, self.a_redo,
                          self.a_fit, self.a_zoom_in, self.a_zoom_out, self.a_next, self.a_prev,
                          self.a_align, self.a_print, self.ex["report"], self.a_dark)]
        html = "<table>" + "".join(f"<tr><td>{t}</td><td><b>{k}</b></td></tr>" for t, k in rows) \
            + "</table>"
        QMessageBox.information(self, "SIMS — keyboard shortcuts", html)

    def _restore_layout(self):
        geo, state = prefs.get("window/geometry"), prefs.get("window/state")
        if isinstance(geo, QByteArray):
            self.restoreGeometry(geo)
        if isinstance(state, QByteArray):
            # a layout saved with another set of docks would leave the new ones stacked
            # anyhow: it is restored only by the window that has exactly those docks
            self.restoreState(state, self._layout_version())
        if prefs.dark():
            QTimer.singleShot(0, lambda: self.set_dark(True))

    def _layout_version(self) -> int:
        import zlib
        return zlib.crc32(",".join([LAYOUT_REVISION, *sorted(self.docks)]).encode()) \
            & 0x7FFFFFFF

    def reset_layout(self):
        """View ▸ Reset layout: the docks as a first start lays them out, the window fitted
        to the screen; remembered from then on."""
        self.restoreState(self._initial_layout, self._layout_version())
        if not self.isMaximized() and not self.isFullScreen():
            self.resize(*default_size())
        self.save_layout()
        self.statusBar().showMessage("Layout reset", 5000)

    def save_layout(self):
        prefs.put("window/geometry", self.saveGeometry())
        prefs.put("window/state", self.saveState(self._layout_version()))

    def _whole_tab_names(self):
        """The docks' tabs say their whole names ("Composite", not "Compos…"); where they do
        not fit, the tab bar scrolls."""
        from PySide6.QtWidgets import QTabBar
        for tb in self.findChildren(QTabBar):
            tb.setElideMode(Qt.TextElideMode.ElideNone)
            tb.setUsesScrollButtons(True)

    def fit_screen(self):
        """The whole window on its screen's available area (a first start, a small screen,
        a layout saved on a larger one): docks shrink (their panels scroll) before the
        route does."""
        screen = self.screen()
        if screen is None or self.isMaximized() or self.isFullScreen():
            return
        g = screen.availableGeometry()
        fw = self.frameGeometry().width() - self.width()
        fh = self.frameGeometry().height() - self.height()
        w = min(self.width(), g.width() - fw)
        h = min(self.height(), g.height() - fh)
        if (w, h) != (self.width(), self.height()):
            self.resize(w, h)
        self._share_with_route()
        self._toolbar_rows()
        fr = self.frameGeometry()
        x = min(max(fr.x(), g.x()), g.right() - fr.width() + 1)
        y = min(max(fr.y(), g.y()), g.bottom() - fr.height() + 1)
        if (x, y) != (fr.x(), fr.y()):
            self.move(x, y)

    def focusNextPrevChild(self, next_: bool) -> bool:
        """Tab and Shift+Tab pass over the panels of docks that are tabs behind others
        (Qt counts them as shown)."""
        ok = super().focusNextPrevChild(next_)
        for _ in range(400):
            f = QApplication.focusWidget()
            if not ok or f is None or not self._behind_a_tab(f):
                return ok
            ok = super().focusNextPrevChild(next_)
        return ok

    def _behind_a_tab(self, w) -> bool:
        x = w
        while x is not None and x is not self:
            if isinstance(x, QDockWidget):
                return x.visibleRegion().isEmpty()
            x = x.parentWidget()
        return False

    def _toolbar_rows(self):
        """The floor plan's bar below the main one when the two do not fit side by side
        (nothing in a bar's overflow)."""
        from PySide6.QtWidgets import QToolBar
        main = self.findChild(QToolBar, "mainToolbar")
        need = main.sizeHint().width() + self.plan_bar.sizeHint().width()
        if need > self.width() and not self.toolBarBreak(self.plan_bar):
            self.insertToolBarBreak(self.plan_bar)
        elif need <= self.width() and self.toolBarBreak(self.plan_bar):
            self.removeToolBarBreak(self.plan_bar)

    #: the route's least share of the window: docks narrower than they would like first
    ROUTE_SHARE = (0.45, 0.5)

    def _share_with_route(self):
        """On a small screen (or a large scale factor) the side and bottom docks give way
        so the route, the main view, keeps about half the window."""
        W, H = self.width(), self.height()
        r = self.route.size()
        if r.width() < self.ROUTE_SHARE[0] * W:
            side = [(k, f) for k, f in (("categories", 0.22), ("composite", 0.30))
                    if self.docks[k].isVisible() and not self.docks[k].isFloating()]
            if side:
                self.resizeDocks([self.docks[k] for k, _f in side],
                                 [max(120, int(W * f)) for _k, f in side],
                                 Qt.Orientation.Horizontal)
        if r.height() < self.ROUTE_SHARE[1] * H and self.docks["problems"].isVisible() \
                and not self.docks["problems"].isFloating():
            self.resizeDocks([self.docks["problems"]], [max(80, int(H * 0.2))],
                             Qt.Orientation.Vertical)

    def showEvent(self, ev):
        super().showEvent(ev)
        if not getattr(self, "_shown_once", False):
            self._shown_once = True
            self.fit_screen()
            QTimer.singleShot(0, self.fit_screen)      # once the frame is known
            QTimer.singleShot(0, self._whole_tab_names)
            # once the window is up, move what exists out of the garbage collector's way:
            # its full passes over the objects of Qt and numpy are pauses every thread waits
            # for (the kernels load in the background from `app.main.run`)
            import gc
            gc.freeze()
            QTimer.singleShot(0, self.hide_stale_tab_bars)

    def hide_stale_tab_bars(self) -> int:
        """Hide the dock tab bars Qt left behind; returns how many.

        Tabifying the docks one after another (and restoring a saved layout) leaves Qt's
        first tab bar of a group on screen at the size and place it had then, no longer
        moved with the layout: one showed over the status bar. A bar in use lies along the
        dock whose tab is current; the others are hidden."""
        from PySide6.QtWidgets import QTabBar
        docks = {d.windowTitle(): d for d in self.docks.values()}
        hidden = 0
        for bar in self.findChildren(QTabBar):
            if bar.parent() is not self or not bar.isVisible() or bar.count() == 0:
                continue
            dock = docks.get(bar.tabText(bar.currentIndex()))
            if dock is None:
                continue
            b, g = bar.geometry(), dock.geometry()
            along = (abs(b.left() - g.left()) <= 4 and abs(b.width() - g.width()) <= 8
                     and (abs(b.top() - g.bottom()) <= 8 or abs(b.bottom() - g.top()) <= 8))
            beside = (abs(b.top() - g.top()) <= 4 and abs(b.height() - g.height()) <= 8
                      and (abs(b.left() - g.right()) <= 8 or abs(b.right() - g.left()) <= 8))
            if not (dock.isVisible() and (along or beside)):
                bar.hide()
                hidden += 1
        return hidden

    def closeEvent(self, ev):
        if not self.maybe_save("closing"):
            ev.ignore()
            return
        self.doc.end_live()
        self.save_layout()
        self.composite.close_dialogs()
        super().closeEvent(ev)
