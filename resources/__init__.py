"""The files SIMS ships, installed as the package `sims_core._resources`.

This folder is the source of truth; pyproject.toml maps it into the package, and
`sims_core.resources.resource()` finds it through importlib.resources.
"""
