# -*- mode: python -*-
# PyInstaller spec of the SIMS one-folder bundle: `make bundle` (dist/sims/), checked by
# `make bundle-check`. Run from the repository root with SIMS installed (not editable) in the
# building environment:  pyinstaller --noconfirm installer/sims.spec
import os

from PyInstaller.utils.hooks import collect_data_files, collect_submodules

HERE = os.path.abspath(SPECPATH)
# no strip: stripping the wheels' auditwheel-patched libraries (numpy's OpenBLAS) breaks them

# one Qt binding only (PyInstaller aborts on two), and none of the Qt modules SIMS does not use
EXCLUDES = [
    "PyQt5", "PyQt6", "PySide2", "tkinter", "matplotlib", "IPython", "OpenGL", "pyqtgraph.opengl",
    "PySide6.QtQml", "PySide6.QtQuick", "PySide6.QtQuickWidgets", "PySide6.QtQuick3D",
    "PySide6.QtQuickControls2", "PySide6.QtWebEngineCore", "PySide6.QtWebEngineWidgets",
    "PySide6.QtWebEngineQuick", "PySide6.QtWebChannel", "PySide6.QtWebSockets",
    "PySide6.Qt3DCore", "PySide6.Qt3DRender", "PySide6.Qt3DInput", "PySide6.Qt3DLogic",
    "PySide6.Qt3DAnimation", "PySide6.Qt3DExtras", "PySide6.QtMultimedia",
    "PySide6.QtMultimediaWidgets", "PySide6.QtCharts", "PySide6.QtDataVisualization",
    "PySide6.QtPdf", "PySide6.QtPdfWidgets", "PySide6.QtDesigner", "PySide6.QtHelp",
    "PySide6.QtBluetooth", "PySide6.QtNfc", "PySide6.QtPositioning", "PySide6.QtSensors",
    "PySide6.QtSql", "PySide6.QtTest", "PySide6.QtUiTools",
]
# Qt libraries, plugins and data the excluded modules would have brought in
DROP = ("translations", "Qt6Qml", "Qt6Quick", "Qt6WebEngine", "Qt6Pdf", "Qt63D",
        "Qt6Multimedia", "Qt6Designer", "qml", "QtWebEngineProcess", "libQt6Qml",
        "libQt6Quick", "libQt6WebEngine", "libQt6Pdf", "libQt63D", "libQt6Multimedia",
        "libQt6Designer",
        # the GTK platform theme (native GTK dialogs; the portal theme stays) and the libraries
        # only it loads (found with ldd over the bundle): about 17 MB
        "libqgtk3", "libgtk-3", "libgdk-3", "libgdk_pixbuf", "libatk-", "libatspi", "libcairo",
        "libpango", "libepoxy", "libharfbuzz", "libgraphite2", "libfribidi", "libthai",
        "libdatrie", "libpixman", "libXcomposite", "libXcursor", "libXdamage", "libXinerama",
        "libXi.", "libXrandr",
        # embedded-Linux (EGLFS) display integrations
        "egldeviceintegrations", "libQt6EglFs")


def keep(entry):
    dest = entry[0].replace("\\", "/")
    return not any(part.startswith(DROP) for part in dest.split("/"))


# pyqtgraph imports these with importlib, out of PyInstaller's sight
hidden = (collect_submodules("sims_core") + collect_submodules("app")
          + ["PySide6.QtOpenGL", "PySide6.QtOpenGLWidgets", "PySide6.QtSvg"])
datas = collect_data_files("sims_core", excludes=["**/__pycache__"])


def analysis(script):
    a = Analysis([os.path.join(HERE, script)], pathex=[], binaries=[], datas=datas,
                 hiddenimports=hidden, hookspath=[],
                 runtime_hooks=[os.path.join(HERE, "rthook_numba.py")],
                 excludes=EXCLUDES, noarchive=False)
    a.binaries = [b for b in a.binaries if keep(b)]
    a.datas = [d for d in a.datas if keep(d)]
    return a


main_a = analysis("sims_main.py")
check_a = analysis("window_check.py")


def exe(a, name):
    return EXE(PYZ(a.pure), a.scripts, [], exclude_binaries=True, name=name, console=True,
               debug=False, strip=False, upx=False)


COLLECT(exe(main_a, "sims"), main_a.binaries, main_a.datas,
        exe(check_a, "sims-window-check"), check_a.binaries, check_a.datas,
        strip=False, upx=False, name="sims")
