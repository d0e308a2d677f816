# PyInstaller runtime hook: PyInstaller's own PySide6 hook, made lazy.
#
# PyInstaller's pyi_rth_pyside6 imports PySide6.QtCore at every start, to register a qt.conf
# that points Qt's prefix at the bundle: 0.17 s before `sims --version` or `sims process`
# says a word, and they never load Qt. This sets the same environment and registers the
# same qt.conf, through PyInstaller's own helper, the moment PySide6.QtCore is first
# imported (the spec leaves PyInstaller's hook out).
import importlib.abc
import importlib.util
import os
import sys

_QT = os.path.join(sys._MEIPASS, "PySide6", "Qt")
os.environ["QT_PLUGIN_PATH"] = os.path.join(_QT, "plugins")
os.environ["QML2_IMPORT_PATH"] = os.path.join(_QT, "qml")


class _QtConfOnFirstImport(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name != "PySide6.QtCore":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:
            return spec
        load = spec.loader.exec_module

        def exec_module(module):
            load(module)
            from _pyi_rth_utils import qt
            qt.create_embedded_qt_conf("PySide6", _QT)

        spec.loader.exec_module = exec_module
        return spec


sys.meta_path.insert(0, _QtConfOnFirstImport())
