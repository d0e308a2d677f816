# -*- mode: python -*-
# PyInstaller spec of the SIMS one-folder bundle: `make bundle` (dist/sims/), checked by
# `make bundle-check`. Run from the repository root with SIMS installed (not editable) in the
# building environment:  pyinstaller --noconfirm installer/sims.spec
import os
import shutil
import subprocess
import sys

from PyInstaller.utils.hooks import collect_data_files, collect_submodules

HERE = os.path.abspath(SPECPATH)
# PyInstaller's strip=True strips every library, and that breaks the wheels' libraries that
# auditwheel patched (numpy's OpenBLAS: "ELF load command address/offset not page-aligned"),
# so only the libraries no wheel repair touched are stripped, by `stripped()` below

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
    "PySide6.QtSql", "PySide6.QtTest", "PySide6.QtUiTools", "PySide6.QtNetwork",
    "PySide6.QtDBus",
    # Pillow's AVIF and Tk support (SIMS reads JPEG photos and common plan images)
    "PIL._avif", "PIL.AvifImagePlugin", "PIL._imagingtk", "PIL.ImageTk",
    # scipy's subpackages that neither scipy.stats nor scipy.signal import
    "scipy.io", "scipy.cluster", "scipy.odr", "scipy.datasets", "scipy.misc",
    "scipy.fftpack", "scipy.differentiate",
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
        "egldeviceintegrations", "libQt6EglFs",
        # Qt's network stack (SIMS opens no sockets; pyqtgraph does not import QtNetwork), the
        # platforms of devices without a desktop (framebuffer, VNC, Vulkan display, EGL), and
        # the touch and keyboard input those platforms read from /dev/input
        "libQt6Network", "libqlinuxfb", "libqvnc", "libqvkkhrdisplay", "libqeglfs",
        "libqminimalegl",
        # Pillow's AVIF codec
        "libavif")


# whole Qt plugin folders: network information and TLS (with the network stack), and the
# touch, tablet and keyboard input of the framebuffer platforms
DROP_PLUGINS = ("networkinformation", "tls", "generic")


def keep(entry):
    dest = entry[0].replace("\\", "/")
    parts = dest.split("/")
    if "plugins" in parts and parts.index("plugins") + 1 < len(parts) \
            and parts[parts.index("plugins") + 1] in DROP_PLUGINS:
        return False
    return not any(part.startswith(DROP) for part in parts)


# pyqtgraph imports these with importlib, out of PyInstaller's sight
hidden = (collect_submodules("sims_core") + collect_submodules("app")
          + ["PySide6.QtOpenGL", "PySide6.QtOpenGLWidgets", "PySide6.QtSvg"])
datas = collect_data_files("sims_core", excludes=["**/__pycache__"])


def _repaired(path):
    """A library a wheel repair (auditwheel's patchelf) rewrote: vendored into a `*.libs`
    folder, or told to look for its libraries there through an $ORIGIN run path."""
    if any(part.endswith(".libs") for part in path.replace("\\", "/").split("/")):
        return True
    out = subprocess.run(["readelf", "-d", path], capture_output=True, text=True).stdout
    return "$ORIGIN" in out


def _elf(path):
    with open(path, "rb") as f:
        return f.read(4) == b"\x7fELF"


STRIP_DIR = os.path.join(workpath, "stripped")


def stripped(entry):
    """The entry with its library stripped of symbols (libllvmlite loses 19 MB, libpython
    17, the standard library's extensions 7, numba's 3.5), or unchanged where stripping is
    unsafe (a repaired wheel library) or not done (not Linux: macOS signs its binaries)."""
    dest, src, kind = entry
    tools = shutil.which("strip") and shutil.which("readelf")
    if (not sys.platform.startswith("linux") or not tools or not os.path.isfile(src)
            or not _elf(src) or _repaired(src)):
        return entry
    out = os.path.join(STRIP_DIR, dest)
    if not os.path.exists(out) or os.path.getmtime(out) < os.path.getmtime(src):
        os.makedirs(os.path.dirname(out), exist_ok=True)
        subprocess.run(["strip", "--strip-unneeded", "-o", out, src], check=True)
        shutil.copymode(src, out)
    return (dest, out, kind)


def analysis(script):
    a = Analysis([os.path.join(HERE, script)], pathex=[], binaries=[], datas=datas,
                 hiddenimports=hidden, hookspath=[],
                 runtime_hooks=[os.path.join(HERE, "rthook_numba.py")],
                 excludes=EXCLUDES, noarchive=False)
    a.binaries = [stripped(b) for b in a.binaries if keep(b)]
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
