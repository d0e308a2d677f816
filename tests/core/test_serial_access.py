"""Whether this login may open serial ports through the dialout group (Linux)."""
from __future__ import annotations

import grp
import os
import pwd
import sys

import pytest

from sims_core.live import ports

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux groups")


@pytest.fixture
def system(monkeypatch):
    """A user `ann` (uid 1000, primary group 1000) and a dialout group (gid 20)."""
    state = {"members": [], "groups": [1000]}
    monkeypatch.setattr(grp, "getgrnam", lambda name: grp.struct_group(
        ("dialout", "x", 20, state["members"])) if name == "dialout"
        else (_ for _ in ()).throw(KeyError(name)))
    monkeypatch.setattr(pwd, "getpwuid", lambda uid: pwd.struct_passwd(
        ("ann", "x", 1000, 1000, "", "/home/ann", "/bin/sh")))
    monkeypatch.setattr(os, "getuid", lambda: 1000)
    monkeypatch.setattr(os, "geteuid", lambda: 1000)
    monkeypatch.setattr(os, "getegid", lambda: 1000)
    monkeypatch.setattr(os, "getgroups", lambda: list(state["groups"]))
    return state


def test_a_user_outside_the_group(system):
    assert ports.dialout_status() == {"group": "dialout", "user": "ann", "member": False,
                                      "active": False, "root": False}


def test_added_with_usermod_but_not_logged_in_again(system):
    system["members"] = ["bob", "ann"]
    st = ports.dialout_status()
    assert st["member"] and not st["active"]


def test_a_login_that_has_the_group(system):
    system["members"], system["groups"] = ["ann"], [1000, 20]
    st = ports.dialout_status()
    assert st["member"] and st["active"]


def test_a_system_without_the_group(system):
    assert ports.dialout_status("uucp") is None


def test_the_command_is_the_one_the_error_message_names():
    assert ports.DIALOUT_COMMAND in ports.DIALOUT_HINT
