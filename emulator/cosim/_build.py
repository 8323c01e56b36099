"""cffi (API mode) build of ``emulator.cosim._rk4_c``: the engine's RK4 step for C plants.

Run by ``make build`` (``mk/cosim-rk4.mk``) as ``.venv/bin/python -m emulator.cosim._build``:
``_rk4.c`` and ``_quadrotor_rhs.c`` are compiled with the core's strict C99 flags plus ``-fPIC
-ffp-contract=off -fno-builtin`` (no fused multiply-add, libm's own sin and cos, so the C code
rounds like the engine's numpy RK4 and the quadrotor's Python model) into ``build/cosim/``, then
linked with the cffi glue into ``emulator/cosim/_rk4_c<EXT_SUFFIX>`` (in place, gitignored), the
pattern of ``plants/crane/_build.py``. Without the extension the engine integrates in Python.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from cffi import FFI

from ground.protocol._cdef import host_cc, install_extension
from plants.crane._build import C_FLAGS as CRANE_C_FLAGS

__all__ = ["CDEF", "C_FLAGS", "build", "make_ffi"]

ROOT = Path(__file__).resolve().parents[2]
SOURCE = Path(__file__).with_name("_rk4.c")
#: C right-hand sides of plants whose model has no C form of its own (the quadrotor).
RHS_SOURCES = [Path(__file__).with_name("_quadrotor_rhs.c")]
BUILD = ROOT / "build" / "cosim"
#: Compile flags of ``_rk4.c``: those of the crane's generated right-hand side (the firmware's
#: standard, plus -fPIC and -ffp-contract=off), the C the step calls.
C_FLAGS = CRANE_C_FLAGS
#: The declarations of ``_rk4.h`` the binding uses.
CDEF = """
#define WNCS_RK4_MAX_STATES 64
#define WNCS_RK4_E_ARG -1000
typedef int (*wncs_rhs_fn)(const double *x, const double *u, const double *xi, const double *p,
                           double *xdot);
int wncs_rk4_step(wncs_rhs_fn f, const double *p, size_t n_x, double *x, const double *u,
                  const double *xi, size_t n_xi, double dt);
int wncs_quadrotor_xdot(const double *x, const double *u, const double *xi, const double *p,
                        double *xdot);
"""


def make_ffi() -> FFI:
    """Return the configured ``FFI`` builder (its object must have been built by :func:`build`).

    Returns
    -------
    cffi.FFI
    """
    ffi = FFI()
    ffi.cdef(CDEF)
    ffi.set_source(
        "emulator.cosim._rk4_c",
        '#include "_rk4.h"\n',
        include_dirs=[str(SOURCE.parent)],
        extra_objects=[str(BUILD / f"{src.stem}.o") for src in [SOURCE, *RHS_SOURCES]],
        extra_compile_args=["-O2", "-Wall", "-Wextra"],
        libraries=["m"],
    )
    return ffi


def build() -> Path:
    """Compile ``_rk4.c`` and the extension; install the extension next to this file.

    Returns
    -------
    pathlib.Path
        Path of the installed extension module.
    """
    BUILD.mkdir(parents=True, exist_ok=True)
    for src in [SOURCE, *RHS_SOURCES]:
        # -fno-builtin: sin and cos stay libm calls (as Python's math module makes them), never
        # merged into one sincos call.
        cmd = [*host_cc(), *C_FLAGS, "-fno-builtin", "-c", str(src)]
        subprocess.run([*cmd, "-o", str(BUILD / f"{src.stem}.o")], check=True)
    built = Path(make_ffi().compile(tmpdir=str(BUILD / "cffi"), verbose=False))
    return install_extension(built, SOURCE.parent)


if __name__ == "__main__":
    print(f"built {build().relative_to(ROOT)}", file=sys.stderr)
