"""The C extension of the navctl Python package (the metadata is in pyproject.toml).

navctl._core is firmware/core (double) with the SPEC 2.3 plant twin and the scenario loader of the
host programs, bound to Python with the CPython C API (navctl/_core.c); navctl._core_f is the same
sources built as the float variant (-DNAVCTL_REAL_FLOAT). Both are compiled with the project's
arithmetic flags (C11, -ffp-contract=off, never -ffast-math), so that they give the bits of
navctl-track and navctl-plan.

    make                                   builds it in place (.venv, then build_ext --inplace)
    pip install .                          any machine with a C compiler and Python >= 3.11
"""
import glob
import os
import shlex

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

# ------------------------------------------------------------------------------------------
# The extension's sources: the one list (paths relative to this file). When a file moves
# (git mv), change it here; the Makefile's dependency list is read from this block.
CORE_SOURCES = sorted(glob.glob("firmware/core/*.c"))
EXT_SOURCES = [
    "navctl/_core.c",                       # the binding (CPython C API)
    *CORE_SOURCES,                          # the tracker, the planner, the metrics
    "sil/plants/tracking_plant.c",          # the SPEC 2.3 plant twin (navctl.track)
    "sil/plants/tracking_experiment.c",     # the experiment loop, shared with navctl-track
    "sil/sim/geometry.c",                   # navctl-plan's world: sensing and clearances
    "sil/sim/plan_run.c",                   # the plan loop, shared with navctl-plan
    "firmware/ports/linux/scenario.c",      # scenario files and --set (navctl.Planner)
    "firmware/ports/linux/json.c",
    "firmware/ports/linux/cli.c",
]
INCLUDE_DIRS = ["firmware/core", "firmware/ports/linux", "sil/plants", "sil/sim"]
# ------------------------------------------------------------------------------------------

# The project's flags (Makefile: CSTD). -ffp-contract=off: no fused multiply-add, the bits of
# the host programs; warnings as errors only in the project's own build (NAVCTL_WERROR=1).
ARITH_FLAGS = ["-std=c11", "-ffp-contract=off", "-fno-fast-math"]
# Only PyInit_* is exported: the core's calls stay direct (no PLT) and the two builds never clash.
VIS_FLAGS = ["-fvisibility=hidden"]
WARN_FLAGS = ["-Wall", "-Wextra", "-pedantic"]
# Flags that would change the results: refused wherever they come from (sysconfig, CFLAGS).
BIT_CHANGING = ("-ffast-math", "-Ofast", "-funsafe-math-optimizations", "-fassociative-math",
                "-freciprocal-math", "-ffp-contract=fast", "-ffp-contract=on", "-ffinite-math-only",
                "-fno-signed-zeros", "-fno-trapping-math", "-fcx-limited-range")


def _version() -> str:
    with open("VERSION", encoding="utf-8") as f:
        return f.read().strip()


def _depends() -> list:
    out = []
    for d in INCLUDE_DIRS + ["navctl"]:
        out += sorted(glob.glob(os.path.join(d, "*.h")))
    return out


class BuildExt(build_ext):
    """build_ext with one object folder per extension (the two real types compile the same
    sources with different macros) and a check of the compiler command line."""

    def build_extension(self, ext):
        cmd = list(self.compiler.compiler_so) + list(ext.extra_compile_args)
        bad = [f for f in cmd if f in BIT_CHANGING]
        if bad:
            raise SystemExit(f"navctl: refusing to build with {' '.join(bad)} (changes the bits; "
                             f"compiler command: {shlex.join(cmd)})")
        orig = self.build_temp
        self.build_temp = os.path.join(orig, ext.name)
        try:
            super().build_extension(ext)
        finally:
            self.build_temp = orig


def _extension(name: str, defines: list) -> Extension:
    werror = ["-Werror"] if os.environ.get("NAVCTL_WERROR") == "1" else []
    return Extension(
        name,
        sources=EXT_SOURCES,
        include_dirs=INCLUDE_DIRS,
        define_macros=defines + [("NAVCTL_VERSION_STR", f'"{_version()}"'),
                                 ("_POSIX_C_SOURCE", "200809L")],
        extra_compile_args=ARITH_FLAGS + VIS_FLAGS + WARN_FLAGS + werror,
        libraries=["m"],
        depends=_depends(),
    )


# NAVCTL_NO_EXT=1: no extension (the Makefile's editable install into .venv; mk/pyext.mk then
# builds it in place, once, with the project's -Werror)
EXTENSIONS = [] if os.environ.get("NAVCTL_NO_EXT") == "1" else [
    _extension("navctl._core", []),
    _extension("navctl._core_f", [("NAVCTL_REAL_FLOAT", None)]),
]

setup(
    ext_modules=EXTENSIONS,
    cmdclass={"build_ext": BuildExt},
)
