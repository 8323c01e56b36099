"""cffi (API mode) build of ``plants.crane._crane_c``: the generated C right-hand side.

Run by ``make build`` (``mk/crane.mk``) as ``.venv/bin/python -m plants.crane._build``:
``_rhs.c`` (written by ``make crane-codegen`` from the sympy derivation) is compiled on its own
with strict C99 flags into ``build/crane/``, then linked with the cffi glue into
``plants/crane/_crane_c<EXT_SUFFIX>`` (built in place, gitignored), the pattern of
``ground/protocol/_build.py``. ``-ffp-contract=off`` keeps every product and sum as written
(no fused multiply-add), so the C code rounds like the numpy code it is tested against.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from cffi import FFI

__all__ = ["CDEF", "C_FLAGS", "build", "make_ffi"]

ROOT = Path(__file__).resolve().parents[2]
SOURCE = Path(__file__).with_name("_rhs.c")
BUILD = ROOT / "build" / "crane"
#: Compile flags of the generated source (the firmware's standard, plus -fPIC).
C_FLAGS = [
    "-std=c99", "-O2", "-fPIC", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror", "-pedantic",
    "-Wconversion",
]  # fmt: skip
#: The declarations of ``_rhs.c`` the binding uses.
CDEF = """
const char *crane_param_name(int i);
int crane_xdot(const double *x, const double *w, const double *xi, const double *p,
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
        "plants.crane._crane_c",
        CDEF,
        extra_objects=[str(BUILD / "rhs.o")],
        extra_compile_args=["-O2", "-Wall", "-Wextra"],
        libraries=["m"],
    )
    return ffi


def build() -> Path:
    """Compile ``_rhs.c`` and the extension; install the extension next to this file.

    Returns
    -------
    pathlib.Path
        Path of the installed extension module.
    """
    BUILD.mkdir(parents=True, exist_ok=True)
    cc = shlex.split(os.environ.get("CC", "cc"))
    subprocess.run([*cc, *C_FLAGS, "-c", str(SOURCE), "-o", str(BUILD / "rhs.o")], check=True)
    built = Path(make_ffi().compile(tmpdir=str(BUILD / "cffi"), verbose=False))
    target = Path(__file__).with_name(built.name)
    # Install by rename: a running process may have the old extension mapped.
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    shutil.copy2(built, tmp)
    os.replace(tmp, target)
    return target


if __name__ == "__main__":
    print(f"built {build().relative_to(ROOT)}", file=sys.stderr)
