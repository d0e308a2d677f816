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
    # the kernels are compiled ahead of time into sims_core._kernels_aot (sims_core/_aot.py):
    # no JIT, no LLVM (llvmlite alone was 160 MB)
    "numba", "llvmlite",
    # Qt's OpenGL binding (8.9 MB; see installer/rthook_qtopengl.py)
    "PySide6.QtOpenGL",
    # build tools nothing imports at run time (PyInstaller would add its pkg_resources hook)
    "setuptools", "pkg_resources", "distutils", "_distutils_hack", "pip", "wheel",
    # TLS and OpenSSL's hashes (4.6 MB of libcrypto): SIMS opens no network connection, and
    # hashlib's own SHA-256 stands in for OpenSSL's
    "ssl", "_ssl", "_hashlib",
    # line editing for an interactive prompt (with libreadline and libtinfo)
    "readline",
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
        "libpango", "libepoxy", "libharfbuzz.", "libgraphite2", "libfribidi", "libthai",
        "libdatrie", "libpixman", "libXcomposite", "libXcursor", "libXdamage", "libXinerama",
        "libXi.", "libXrandr",
        # embedded-Linux (EGLFS) display integrations
        "egldeviceintegrations", "libQt6EglFs", "libQt6EglFS",
        # Qt's network stack (SIMS opens no sockets; pyqtgraph does not import QtNetwork), the
        # platforms of devices without a desktop (framebuffer, VNC, Vulkan display, EGL), and
        # the touch and keyboard input those platforms read from /dev/input
        "libQt6Network", "libqlinuxfb", "libqvnc", "libqvkkhrdisplay", "libqeglfs",
        "libqminimalegl",
        # Pillow's AVIF codec
        "libavif",
        # CUPS and what only it loads (TLS, Kerberos, Avahi: 9 MB). Qt's print plugin links
        # the system's libcups, which every Linux that prints through CUPS has; without it
        # the print dialog still prints to PDF
        "libcups", "libgnutls", "libunistring", "libp11-kit", "libidn2", "libnettle",
        "libhogweed", "libgmp", "libtasn1", "libgssapi_krb5", "libkrb5", "libk5crypto",
        "libkeyutils", "libcom_err", "libavahi", "libresolv",
        # libraries nothing in the bundle links (found with readelf over it): GIO with its
        # mount and SELinux helpers, and the JPEG and GBM libraries of the dropped GTK
        # theme and OpenGL integrations (Pillow and Qt carry their own JPEG code)
        "libgio-2.0", "libgobject-2.0", "libgmodule-2.0", "libmount", "libblkid",
        "libselinux", "libjpeg.so", "libgbm")


# whole Qt plugin folders: network information and TLS (with the network stack), the
# touch, tablet and keyboard input of the framebuffer platforms, and Wayland's buffer
# integrations for OpenGL windows (SIMS's widgets draw in software and reach Wayland
# through shared memory)
DROP_PLUGINS = ("networkinformation", "tls", "generic", "wayland-graphics-integration-client")


def keep(entry):
    dest = entry[0].replace("\\", "/")
    parts = dest.split("/")
    if "plugins" in parts and parts.index("plugins") + 1 < len(parts) \
            and parts[parts.index("plugins") + 1] in DROP_PLUGINS:
        return False
    return not any(part.startswith(DROP) for part in parts)


# pyqtgraph imports these with importlib, out of PyInstaller's sight: QtOpenGLWidgets when its
# plot curves are imported (a class of its OpenGL view, which SIMS never turns on, derives
# from QOpenGLWidget; QtOpenGL itself is left out: installer/rthook_qtopengl.py), and QtSvg;
# the compiled kernels are imported by name (sims_core/_aot.py)
hidden = (collect_submodules("sims_core") + collect_submodules("app")
          + ["PySide6.QtOpenGLWidgets", "PySide6.QtSvg", "sims_core._kernels_aot"])
datas = collect_data_files("sims_core", excludes=["**/__pycache__"])


def _wheel_lib(path):
    """A library vendored into a wheel's `*.libs` folder by its repair (auditwheel): numpy's
    and scipy's OpenBLAS, libgfortran, Pillow's codecs. Stripping these breaks them
    (OpenBLAS: "ELF load command address/offset not page-aligned"), since the repair's
    patchelf moved their segments; the extension modules it only gave a run path strip
    cleanly (`make bundle-check` imports every one the window and the core load)."""
    return any(part.endswith(".libs") for part in path.replace("\\", "/").split("/"))


def _elf(path):
    with open(path, "rb") as f:
        return f.read(4) == b"\x7fELF"


STRIP_DIR = os.path.join(workpath, "stripped")


def stripped(entry):
    """The entry with its library stripped of symbols (libpython loses 17 MB, the standard
    library's extensions 7, numpy's, scipy's, Pillow's and Qt's extension modules 7), or
    unchanged where stripping is unsafe (a wheel's `*.libs`) or not done (not Linux: macOS
    signs its binaries)."""
    dest, src, kind = entry
    if (not sys.platform.startswith("linux") or not shutil.which("strip")
            or not os.path.isfile(src) or not _elf(src) or _wheel_lib(dest) or _wheel_lib(src)):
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
                 runtime_hooks=[os.path.join(HERE, "rthook_qtopengl.py"),
                                os.path.join(HERE, "rthook_qt_lazy.py")],
                 excludes=EXCLUDES, noarchive=False)
    # PyInstaller's PySide6 hook imports QtCore at every start (0.17 s): the lazy one in
    # installer/rthook_qt_lazy.py does its work when Qt is first imported
    a.scripts = [s for s in a.scripts if s[0] != "pyi_rth_pyside6"]
    a.binaries = [stripped(b) for b in a.binaries if keep(b)]
    a.datas = [d for d in a.datas if keep(d)]
    return a


a = analysis("sims_main.py")
# one executable: `sims --window-check OUT.png` is the bundle's own check (sims_main.py)
exe = EXE(PYZ(a.pure), a.scripts, [], exclude_binaries=True, name="sims", console=True,
          debug=False, strip=False, upx=False)
COLLECT(exe, a.binaries, a.datas, strip=False, upx=False, name="sims")


def link_duplicates(folder):
    """Identical libraries collected twice (numpy's and scipy's wheels each vendor the same
    libgfortran and libquadmath into their `*.libs`) become one file and a relative link."""
    import hashlib
    seen = {}
    for d, _, files in sorted(os.walk(folder)):
        for name in sorted(files):
            path = os.path.join(d, name)
            if os.path.islink(path) or not _elf(path):
                continue
            with open(path, "rb") as f:
                key = (name, hashlib.sha256(f.read()).hexdigest())
            if key in seen:
                os.remove(path)
                os.symlink(os.path.relpath(seen[key], d), path)
            else:
                seen[key] = path


link_duplicates(os.path.join(DISTPATH, "sims"))
