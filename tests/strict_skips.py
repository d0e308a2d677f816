"""A run that fails on an unexpected skip (`SIMS_STRICT_SKIPS=1`, which `make test` sets).

A test that cannot run here says why and skips. Some reasons are the machine's and cannot be
helped by installing anything (no pseudo-terminals on this platform, no filesystem that can
be mounted without root, a pseudo-terminal name another process took first): those are
listed, loudly, and the run passes. Any other skip, such as a tool that `make test` should
have installed and did not, fails the run, so that a test silently not run is never taken
for a test passed."""
from __future__ import annotations

import os

import pytest

#: the skips that say something about the machine, not about what `make test` installs
MACHINE_REASONS = (
    "needs pseudo-terminals",
    "no new pseudo-terminal was named",     # another process opened the freed name first
    "cannot mount",
    "no small filesystem can be mounted",
    "the display check is for Linux",
    "Linux groups",
    "no free X display number",
    "numba disabled",                       # SIMS_NO_JIT=1 asked for plain Python
    "the walk kept its viewpoints",         # a case the sample's geometry may not reach
    "no C compiler",                        # the kernels run with the JIT instead
)

_skips: list = []


def _reason(report) -> str:
    r = report.longrepr
    if isinstance(r, tuple) and len(r) == 3:
        return str(r[2]).removeprefix("Skipped: ")
    return str(r)


def pytest_runtest_logreport(report):
    if report.skipped and not hasattr(report, "wasxfail"):
        _skips.append((report.nodeid, _reason(report)))


def unexpected(skips) -> list:
    """The skips of `skips` ((nodeid, reason)) whose reason is not the machine's."""
    return [(n, r) for n, r in skips if not any(m in r for m in MACHINE_REASONS)]


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if not _skips:
        return
    tr = terminalreporter
    tr.section("skipped tests, and why")
    for nodeid, reason in _skips:
        tr.line(f"{nodeid}: {reason}")
    bad = unexpected(_skips)
    if bad and os.environ.get("SIMS_STRICT_SKIPS") == "1":
        tr.line("")
        tr.line(f"{len(bad)} skip(s) for a reason that is not the machine's (a tool "
                f"make test should install?): the run fails (SIMS_STRICT_SKIPS=1)",
                red=True, bold=True)


def pytest_sessionfinish(session, exitstatus):
    if getattr(session.config, "workerinput", None) is not None:
        return                              # an xdist worker: the controller decides
    if os.environ.get("SIMS_STRICT_SKIPS") == "1" and unexpected(_skips) \
            and session.exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
