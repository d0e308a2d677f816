"""The package layout: every module imports alone, imports run one way (no circle, even
counting imports inside functions and the packages an import runs), the window never takes
from the command line, the automation surface is for tests, and numba loads only when it pays
(docs/architecture.md)."""
from __future__ import annotations

import ast
import json
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT, SAMPLE

PACKAGES = ("sims_core", "app")


def _modules() -> list:
    out = []
    for pkg in PACKAGES:
        base = os.path.join(ROOT, pkg)
        for root, dirs, files in os.walk(base):
            dirs[:] = [d for d in dirs if d != "__pycache__"]
            for f in files:
                if f.endswith(".py"):
                    rel = os.path.relpath(os.path.join(root, f), ROOT)[:-3].replace(os.sep, ".")
                    out.append(rel[: -len(".__init__")] if rel.endswith(".__init__") else rel)
    return sorted(out)


# A child with nothing of SIMS loaded forks once per module; each fork imports its module
# alone and reports. Forking keeps it fast (no interpreter start per module) and each import
# still begins with no module of SIMS, numpy or Qt in memory.
_FORK_EACH = r"""
import json, os, sys, traceback
mods = json.loads(sys.argv[1])
# the libraries SIMS builds on load once, before the forks: each child then imports one of
# SIMS's modules with none of SIMS's others loaded, which is what the test is about (a
# library's name is still bound only in a module that imports it)
import numpy, scipy, scipy.signal, scipy.stats, PIL.Image, piexif, serial
if os.environ.get("QT_QPA_PLATFORM"):
    import PySide6.QtCore, PySide6.QtGui, PySide6.QtWidgets, pyqtgraph
failed = {}
running = {}

def reap():
    pid, _ = os.wait()
    m, r = running.pop(pid)
    with os.fdopen(r, "rb") as f:
        msg = f.read().decode()
    if msg:
        failed[m] = msg

for m in mods:
    if len(running) >= 2:           # the machine's two cores
        reap()
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(r)
        try:
            __import__(m)
            msg = b""
        except BaseException:
            msg = traceback.format_exc().strip().splitlines()[-1].encode()
        os.write(w, msg)
        os._exit(0)
    os.close(w)
    running[pid] = (m, r)
while running:
    reap()
print(json.dumps(failed))
"""


def test_every_module_imports_alone_in_a_fresh_interpreter():
    mods = _modules()
    assert "sims_core.formats.walklog_file" in mods and "sims_core.photos.hugin_refine" in mods
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    res = subprocess.run([sys.executable, "-c", _FORK_EACH, json.dumps(mods)], cwd=ROOT,
                         env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout) == {}


def _path(module: str) -> tuple:
    pkg = os.path.join(ROOT, *module.split("."), "__init__.py")
    if os.path.exists(pkg):
        return pkg, True
    return os.path.join(ROOT, *module.split(".")) + ".py", False


def _module_level_imports(path: str, module: str, is_pkg: bool, everywhere=False) -> set:
    """Modules of SIMS that `module` imports when it is imported (not inside functions);
    with `everywhere`, every import the file holds, inside functions and classes too."""
    tree = ast.parse(open(path, encoding="utf-8").read())
    package = module if is_pkg else module.rpartition(".")[0]
    known = set(_modules())
    out = set()

    def top_level(nodes):
        for node in nodes:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                continue
            if isinstance(node, ast.If) or isinstance(node, ast.Try):
                yield from top_level(getattr(node, "body", []))
                yield from top_level(getattr(node, "orelse", []))
                for h in getattr(node, "handlers", []):
                    yield from top_level(h.body)
                continue
            yield node

    for node in (ast.walk(tree) if everywhere else top_level(tree.body)):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] in PACKAGES:
                    out.add(a.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] not in PACKAGES:
                continue
            out.add(target)
            for a in node.names:  # `from . import x` imports the submodule x
                if f"{target}.{a.name}" in known:
                    out.add(f"{target}.{a.name}")
    return {m for m in out if m != module}


def _cycles(graph: dict) -> list:
    """The import circles of `graph` (module -> modules it imports), as paths."""
    cycles = []
    state = {}

    def visit(m, stack):
        state[m] = 1
        for t in sorted(graph.get(m, ())):
            if state.get(t) == 1:
                cycles.append(stack[stack.index(t):] + [t])
            elif t in graph and not state.get(t):
                visit(t, stack + [t])
        state[m] = 2

    for m in graph:
        if not state.get(m):
            visit(m, [m])
    return cycles


def test_no_module_level_import_circle():
    graph = {}
    for m in _modules():
        path, is_pkg = _path(m)
        # a module's import of its own package (implied by importing it) is no circle
        graph[m] = {t for t in _module_level_imports(path, m, is_pkg)
                    if not m.startswith(t + ".")}
    assert _cycles(graph) == []


def _full_graph() -> dict:
    """Every import of every file of SIMS, inside functions too, with the packages each
    import runs first (`a.b.c` runs `a/__init__` and `a/b/__init__`)."""
    known = set(_modules())
    graph = {}
    for m in known:
        path, is_pkg = _path(m)
        targets = set()
        for t in _module_level_imports(path, m, is_pkg, everywhere=True):
            parts = t.split(".")
            targets.update(".".join(parts[:k]) for k in range(1, len(parts) + 1))
        graph[m] = {t for t in targets if t in known and t != m and not m.startswith(t + ".")}
    return graph


def test_imports_run_one_way_even_inside_functions():
    """No circle among the files of sims_core and app even counting the imports made
    inside functions (a module may defer an import, not make a circle of it)."""
    assert _cycles(_full_graph()) == []


def test_the_graph_sees_an_import_inside_a_function(tmp_path):
    """The check above can fail: an import inside a function is an edge."""
    f = tmp_path / "m.py"
    f.write_text("def later():\n    from app.window import MainWindow\n")
    assert "app.window" in _module_level_imports(str(f), "app.probe", False, everywhere=True)
    assert "app.window" not in _module_level_imports(str(f), "app.probe", False)
    assert _cycles({"a": {"b"}, "b": {"a"}}) == [["a", "b", "a"]]


def test_the_window_never_imports_the_command_line():
    """What the window and the `sims` command both need lives in the core."""
    graph = _full_graph()
    bad = {m: sorted(t for t in ts if t.startswith("sims_core.cli"))
           for m, ts in graph.items() if m.startswith("app")}
    assert {m: ts for m, ts in bad.items() if ts} == {}


def test_only_the_gui_command_may_use_the_automation_surface():
    """app.automation drives the real window for tests (and the tools that work like
    them: benchmarks, screenshots, the installer's check); nothing of the product uses it
    but the `gui` command."""
    graph = _full_graph()
    users = sorted(m for m, ts in graph.items() if "app.automation" in ts)
    assert set(users) <= {"sims_core.cli.gui"}, users


def test_the_core_never_imports_the_window():
    graph = _full_graph()
    bad = {m: sorted(t for t in ts if t.startswith("app"))
           for m, ts in graph.items() if m.startswith("sims_core") and m != "sims_core.cli.gui"}
    assert {m: ts for m, ts in bad.items() if ts} == {}


def test_top_level_keeps_only_what_everything_shares():
    top = [f for f in os.listdir(os.path.join(ROOT, "sims_core")) if f.endswith(".py")]
    assert len(top) <= 12, top
    rooms = {d for d in os.listdir(os.path.join(ROOT, "sims_core"))
             if os.path.isdir(os.path.join(ROOT, "sims_core", d, "")) and d != "__pycache__"}
    assert {"formats", "processing", "photos", "analysis", "sim", "cli", "live"} <= rooms


def test_architecture_table_names_every_subpackage():
    doc = open(os.path.join(ROOT, "docs", "architecture.md"), encoding="utf-8").read()
    for room in ("formats", "processing", "processing/heading", "photos", "analysis", "sim", "live",
                 "cli"):
        assert f"sims_core/{room}/" in doc, room
    for room in ("document", "views", "panels"):
        assert f"app/{room}/" in doc, room


_PROBE = r"""
import json, sys
from sims_core.cli.main import main
code = main(sys.argv[1:])
from sims_core import _jit
print(json.dumps({"code": code, "numba": "numba" in sys.modules, "active": _jit.active(),
                  "scipy": "scipy" in sys.modules, "PIL": "PIL" in sys.modules}),
      file=sys.stderr)
"""


def _probe(*args, **env):
    res = subprocess.run([sys.executable, "-c", _PROBE, *args], cwd=ROOT,
                         env=dict(os.environ, **env), capture_output=True, text=True,
                         timeout=300)
    return json.loads(res.stderr.strip().splitlines()[-1])


def test_help_and_small_decode_load_no_heavy_module():
    assert _probe("decode", os.path.join(SAMPLE, "walk.dat")) == {
        "code": 0, "numba": False, "active": False, "scipy": False, "PIL": False}


def test_process_of_the_sample_stays_plain_python():
    got = _probe("process", SAMPLE, "--json", os.devnull)
    assert got["code"] == 0 and got["numba"] is False


@pytest.mark.skipif(os.environ.get("SIMS_NO_JIT") == "1", reason="numba disabled")
def test_a_large_input_switches_to_compiled_kernels():
    """(Without the kernels compiled ahead of time, which take any input from the first
    call and never import numba: tests/core/test_aot.py.)"""
    got = _probe("decode", os.path.join(SAMPLE, "walk.dat"), SIMS_JIT_MIN_ITEMS="1000",
                 SIMS_NO_AOT="1")
    assert got["code"] == 0 and got["numba"] is True and got["active"] is True
