"""The wheel ships the kernels compiled ahead of time (sims_core/_aot.py), where it can.

Everything else about the package is in pyproject.toml. A non-editable build (`pip install
.`, `pip wheel .`, the bundle) compiles every kernel into `sims_core/_kernels_aot` with
numba.pycc and a C compiler, so an installed SIMS runs its first long walk at full speed
with numba never imported; the wheel is then tagged for this Python and platform. Where the
build has no C compiler (or SIMS_BUILD_KERNELS=0), the wheel is pure Python and SIMS runs its
kernels with numba's JIT. An editable install (`make setup`) leaves the kernels to
`python -m sims_core._aot_build`, which builds them in the tree.
"""
import os
import shutil
import sys
import sysconfig

from setuptools import Distribution, setup
from setuptools.command.build_py import build_py

def _compiler() -> bool:
    cc = (os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc").split()[0]
    return shutil.which(cc) is not None


def _wanted() -> bool:
    """Whether this build compiles the kernels."""
    if os.environ.get("SIMS_BUILD_KERNELS") == "0":
        return False
    try:
        import numba  # noqa: F401  (pyproject's build requirements bring it)
    except ImportError:
        return False
    return _compiler()


class BuildPyWithKernels(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False) or not _wanted():
            return
        target = os.path.join(os.path.abspath(self.build_lib), "sims_core")
        sys.path.insert(0, os.path.abspath(self.build_lib))  # the copies being packed
        try:
            from sims_core._aot_build import build
            build(target, quiet=True)
            print(f"sims: kernels compiled ahead of time into {target}")
        except Exception as e:          # the JIT remains: a slower first run, same results
            print(f"sims: the kernels were not compiled ahead of time ({e}); SIMS will "
                  f"compile them with numba's JIT instead", file=sys.stderr)
        finally:
            sys.path.remove(os.path.abspath(self.build_lib))


class WithKernels(Distribution):
    def has_ext_modules(self):
        # a compiled module inside: installed as platform code, and the wheel tagged for
        # this interpreter and platform
        return _wanted()


setup(distclass=WithKernels, cmdclass={"build_py": BuildPyWithKernels})
