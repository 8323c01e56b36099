"""cffi (API mode) build of the firmware application for the host, one extension per plant.

``python -m emulator.node._build PLANT`` compiles ``firmware/app/wnc_app.c``,
``firmware/app/wnc_bench.c`` and ``firmware/core/*.c`` with the core's strict flags against
``build/firmware/<PLANT>/wnc_app_config.h`` (generated from ``firmware/config/<PLANT>.toml``) and
links them into ``emulator/node/_app_<PLANT><EXT_SUFFIX>`` (in place, gitignored). The board
support (wnc_bsp.h) is not compiled: the application logic does not call it, the co-simulation
plays the board's part (time, UART bytes, sensor values).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from cffi import FFI

from ground.protocol._build import CORE_FLAGS, INCLUDE_DIRS
from ground.protocol._cdef import host_cc

__all__ = ["APP_CDEF", "build"]

ROOT = Path(__file__).resolve().parents[2]
APP = ROOT / "firmware" / "app"
CORE = ROOT / "firmware" / "core"

# The application's state stays opaque to Python except the fields read every tick; the glue
# functions below copy counters out, so no core struct layout is duplicated here.
APP_CDEF = """
typedef struct {
    float measured[...]; float command[...]; uint8_t safe; uint8_t have_complete; ...;
} wnc_app_t;
int wnc_app_init(wnc_app_t *app, uint32_t now);
int wnc_app_on_bytes(wnc_app_t *app, uint8_t stream, uint32_t now, const uint8_t *bytes, size_t n);
void wnc_app_set_measured(wnc_app_t *app, const float *values);
int wnc_app_tick(wnc_app_t *app, uint32_t now, uint8_t *frame, size_t *frame_len);
size_t wnc_app_bench_report(const wnc_app_t *app, uint32_t now, uint8_t *buf, size_t cap);
#define WNC_APP_N_MEASURED ...
#define WNC_APP_N_COMMANDS ...
#define WNC_FRAME_MAX_LEN ...
typedef struct {
    uint32_t released, incomplete, no_done, frames_ok, duplicates, late, bad_crc;
    uint32_t tx_frames, safe_entries, ticks;
} wncn_counters_t;
void wncn_counters(const wnc_app_t *app, wncn_counters_t *out);
"""

_GLUE = """
#include "wnc_app.h"
typedef struct {
    uint32_t released, incomplete, no_done, frames_ok, duplicates, late, bad_crc;
    uint32_t tx_frames, safe_entries, ticks;
} wncn_counters_t;
static void wncn_counters(const wnc_app_t *app, wncn_counters_t *out) {
    out->released = app->rx.cnt.released;
    out->incomplete = app->rx.cnt.incomplete;
    out->no_done = app->rx.cnt.no_done;
    out->frames_ok = app->rx.cnt.frames_ok;
    out->duplicates = app->rx.cnt.duplicates;
    out->late = app->rx.cnt.late;
    out->bad_crc = app->rx.dec.cnt.bad_crc;
    out->tx_frames = app->tx.cnt.frames_sent;
    out->safe_entries = app->cnt.safe_entries;
    out->ticks = app->cnt.ticks;
}
"""


def build(plant: str) -> Path:
    """Compile the application for ``plant`` and install its extension next to this file."""
    cfg_dir = ROOT / "build" / "firmware" / plant
    if not (cfg_dir / "wnc_app_config.h").is_file():
        raise SystemExit(f"{cfg_dir}/wnc_app_config.h missing: run make firmware-app first")
    out = ROOT / "build" / "node" / plant
    out.mkdir(parents=True, exist_ok=True)
    includes = [*INCLUDE_DIRS, APP, cfg_dir]
    objects = []
    for src in [APP / "wnc_app.c", APP / "wnc_bench.c", *sorted(CORE.glob("*.c"))]:
        obj = out / f"{src.stem}.o"
        cmd = [*host_cc(), *CORE_FLAGS, *(f"-I{d}" for d in includes), "-c", str(src),
               "-o", str(obj)]
        subprocess.run(cmd, check=True)
        objects.append(str(obj))
    ffi = FFI()
    ffi.cdef(APP_CDEF)
    ffi.set_source(
        f"emulator.node._app_{plant}",
        _GLUE,
        include_dirs=[str(d) for d in includes],
        extra_objects=objects,
        extra_compile_args=["-O2", "-Wall", "-Wextra"],
    )
    built = Path(ffi.compile(tmpdir=str(out / "cffi"), verbose=False))
    target = Path(__file__).with_name(built.name)
    # Install by rename, never by overwriting: a running process has the old extension mapped,
    # and writing into that file in place crashes it (SIGSEGV in whatever C call comes next).
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    shutil.copy2(built, tmp)
    os.replace(tmp, target)
    return target


if __name__ == "__main__":
    for name in sys.argv[1:]:
        print(f"built {build(name).relative_to(ROOT)}", file=sys.stderr)
