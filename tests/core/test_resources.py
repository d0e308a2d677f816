"""The shipped files are found through importlib.resources, and every package is packaged."""
from __future__ import annotations

import os
import tomllib

from setuptools import find_packages

from sims_core.resources import resource
from tests.conftest import ROOT


def test_the_packages_listed_in_pyproject_are_every_package_of_the_checkout():
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        listed = tomllib.load(f)["tool"]["setuptools"]["packages"]
    found = find_packages(ROOT, include=["sims_core*", "app*"])
    assert sorted(listed) == sorted(found + ["sims_core._resources"])


def test_resource_gives_real_paths_of_the_shipped_files():
    assert os.path.isfile(resource("cameras.json"))
    assert os.path.isfile(resource("sample_walk", "walk.dat"))
    assert os.path.isdir(resource("sample_walk", "photos"))
    # in the checkout (editable install) the package data is the top-level resources/ itself
    assert os.path.samefile(resource("sample_walk"), os.path.join(ROOT, "resources", "sample_walk"))
