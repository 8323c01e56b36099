"""cffi (API mode) build of ``ground.protocol._wnc_core`` over the C core's own sources.

Run by ``make build`` (``mk/binding.mk``) as ``.venv/bin/python -m ground.protocol._build``:

1. every ``firmware/core/*.c`` is compiled on its own with the core's strict flags
   (``-std=c99 -pedantic -Wconversion -Werror``, position independent) into ``build/binding/``;
   the Python glue is compiled separately with the flags Python.h needs, so the core keeps exactly
   its C99 semantics;
2. the cdef is derived from the public headers ``firmware/core/wnc_*.h``
   (:mod:`ground.protocol._cdef`); cffi then checks every struct layout against the real headers;
3. the glue plus the objects are linked into ``ground/protocol/_wnc_core<EXT_SUFFIX>``
   (built in place, gitignored).

The generated MAVLink C headers must exist in ``build/mavlink`` (the core's make rule).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from cffi import FFI

from ground.protocol._cdef import cdef_from_headers, host_cc, install_extension

__all__ = ["CORE_FLAGS", "HEADERS", "INCLUDE_DIRS", "build", "make_ffi"]

ROOT = Path(__file__).resolve().parents[2]
CORE = ROOT / "firmware" / "core"
BUILD = ROOT / "build" / "binding"
INCLUDE_DIRS = [CORE, ROOT / "build" / "mavlink"]
#: Public headers of the core (every ``wnc_*.h``), in a stable order.
HEADERS = sorted(CORE.glob("wnc_*.h"))
#: Compile flags of the core sources (the core's own standard, plus -fPIC for the extension).
CORE_FLAGS = [
    "-std=c99", "-O2", "-fPIC", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion",
]  # fmt: skip
#: Preprocessor defines shared by the core objects, the glue and the cdef (struct layouts).
#: The ground station signs its commands (issue 12): the binding has the signing code.
DEFINES: list[str] = ["-DWNC_WITH_SIGNING=1"]
#: Binding-side helper compiled into the glue (not part of the core); its declaration.
SWEEP_SOURCE = Path(__file__).with_name("_sweep.c")
SWEEP_CDEF = """
int wncb_recon_sweep(wnc_recon_mode_t mode, const float *samples, size_t n_samples, uint32_t t0,
                     uint32_t period_ticks, const uint32_t *grid, size_t n_grid, float *out);
"""


#: The core's version string (a string macro, which a cdef cannot name), as a constant.
VERSION_CDEF = "static const char *const wncb_version_string;\n"
VERSION_SOURCE = "static const char *const wncb_version_string = WNC_VERSION_STRING;\n"


def make_ffi() -> FFI:
    """Return the configured ``FFI`` builder (cdef from the headers, glue source, objects).

    Returns
    -------
    cffi.FFI
        Builder ready for ``compile``; its objects must have been built by :func:`build`.
    """
    ffi = FFI()
    ffi.cdef(cdef_from_headers(HEADERS, INCLUDE_DIRS, DEFINES) + SWEEP_CDEF + VERSION_CDEF)
    objects = [str(BUILD / f"{src.stem}.o") for src in sorted(CORE.glob("*.c"))]
    ffi.set_source(
        "ground.protocol._wnc_core",
        "".join(f'#include "{h.name}"\n' for h in HEADERS) + SWEEP_CDEF + VERSION_SOURCE,
        include_dirs=[str(d) for d in INCLUDE_DIRS],
        sources=[str(SWEEP_SOURCE)],
        extra_objects=objects,
        extra_compile_args=["-O2", "-Wall", "-Wextra", *DEFINES],
    )
    return ffi


def _compile_core() -> None:
    BUILD.mkdir(parents=True, exist_ok=True)
    for src in sorted(CORE.glob("*.c")):
        obj = BUILD / f"{src.stem}.o"
        cmd = [*host_cc(), *CORE_FLAGS, *DEFINES, *(f"-I{d}" for d in INCLUDE_DIRS)]
        subprocess.run([*cmd, "-c", str(src), "-o", str(obj)], check=True)


def build() -> Path:
    """Compile the core and the extension; install the extension next to this file.

    Returns
    -------
    pathlib.Path
        Path of the installed extension module.
    """
    if not (ROOT / "build" / "mavlink").is_dir():
        raise SystemExit("build/mavlink missing: generate the MAVLink C headers first (make build)")
    _compile_core()
    built = Path(make_ffi().compile(tmpdir=str(BUILD / "cffi"), verbose=False))
    return install_extension(built, Path(__file__).parent)


if __name__ == "__main__":
    print(f"built {build().relative_to(ROOT)}", file=sys.stderr)
