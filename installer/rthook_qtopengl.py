# PyInstaller runtime hook: Qt's OpenGL binding is left out of the bundle (8.9 MB).
#
# pyqtgraph imports PySide6.QtOpenGL whenever its plot curves are imported, for the OpenGL
# drawing SIMS never turns on (pyqtgraph's useOpenGL stays off), and touches the module's
# contents only on that path. In its place this registers a module whose every attribute
# raises AttributeError with the reason, so the import succeeds and a use, should one ever
# come, fails loudly rather than obscurely.
import sys
import types


class _LeftOut(types.ModuleType):
    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        raise AttributeError(f"PySide6.QtOpenGL.{name}: Qt's OpenGL binding is not in this "
                             "bundle (SIMS draws without OpenGL)")


if "PySide6.QtOpenGL" not in sys.modules:
    sys.modules["PySide6.QtOpenGL"] = _LeftOut("PySide6.QtOpenGL")
