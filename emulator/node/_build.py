"""cffi (API mode) build of the plant-side firmware on the host board, one per node description.

``python -m emulator.node._build NODE`` compiles, with the core's strict flags, the board's own
main loop (``firmware/app/wnc_main.c``, board-in-the-loop variant ``WNC_APP_HIL=1``: sensors and
actuator values cross the bench link), ``firmware/app/wnc_app.c``, ``firmware/app/wnc_bench.c``,
the host board ``firmware/host/bsp_host.c`` (wnc_bsp.h driven by the co-simulation) and
``firmware/core/*.c`` against ``build/firmware/<NODE>/wnc_app_config.h`` (generated from
``firmware/config/<NODE>.toml``, NODE the node description's name), and links them with the
co-simulation's side of the board (``_host_node.c``: timer, radio and bench bytes) into
``emulator/node/_app_<NODE sanitised><EXT_SUFFIX>`` (:mod:`emulator.node.image_name`; in place,
gitignored). Only ``main()`` is left out: the co-simulation calls
``wnc_main_poll()`` instead of the board's endless loop.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from cffi import FFI

from emulator.node.image_name import module_name
from ground.protocol._build import CORE_FLAGS, INCLUDE_DIRS
from ground.protocol._cdef import host_cc, install_extension

__all__ = ["APP_CDEF", "build", "node_cdef"]

ROOT = Path(__file__).resolve().parents[2]
APP = ROOT / "firmware" / "app"
CORE = ROOT / "firmware" / "core"
HOST = ROOT / "firmware" / "host"
#: The co-simulation's side of the host board (in the extension, not in the firmware).
NODE_SOURCE = Path(__file__).with_name("_host_node.c")
#: Firmware sources of the node: the board main loop, the application, the host board, the core.
FIRMWARE_SOURCES = [APP / "wnc_main.c", APP / "wnc_app.c", APP / "wnc_bench.c", HOST / "bsp_host.c"]
#: The board-in-the-loop image: the co-simulation's plant gives and takes SI values, as the
#: bench link does (the ADC/PWM image would quantise them to the board's counts).
#: With the signing code (issue 12): the node verifies signed commands when given a key
#: (:class:`~emulator.node.emulated.EmulatedNode` ``key``), as the Mega and PIC32 images do.
FIRMWARE_DEFINES = ["-DWNC_APP_HIL=1", "-DWNC_WITH_SIGNING=1"]

# The application's state stays opaque to Python except the fields read every tick (and by
# hil/pty_board.py); the glue (_host_node.h) copies counters out, so no core struct layout is
# duplicated here.
APP_CDEF = """
typedef struct {
    float measured[...]; float command[...]; uint8_t safe; uint8_t have_complete; ...;
} wnc_app_t;
typedef struct { wnc_app_t app; ...; } wncn_node_t;
size_t wnc_app_bench_report(const wnc_app_t *app, uint32_t now, uint8_t *buf, size_t cap);
#define WNC_APP_N_MEASURED ...
#define WNC_APP_N_COMMANDS ...
#define WNC_FRAME_MAX_LEN ...
"""


def node_cdef() -> str:
    """Return the cdef of the extension: :data:`APP_CDEF` plus the glue's own declarations.

    The counters struct and the ``wncn_*`` prototypes are read from ``_host_node.h`` (cffi strips
    the comments), so that the header and the cdef cannot drift apart.

    Returns
    -------
    str
        The cdef text.
    """
    text = NODE_SOURCE.with_suffix(".h").read_text()
    struct = r"^typedef struct wncn_counters \{.*?\} wncn_counters_t;"
    counters = re.search(struct, text, re.M | re.S)
    if counters is None:
        raise SystemExit("_host_node.h: wncn_counters_t not found")
    functions = re.findall(r"^(?:int|void) wncn_\w+\([^;]*\);", text, re.M)
    return APP_CDEF + counters.group(0) + "\n" + "\n".join(functions) + "\n"


def build(node: str) -> Path:
    """Compile the application of node description ``node`` and install its extension here.

    Parameters
    ----------
    node : str
        Name of the node description (``firmware/config/<node>.toml``), whose header
        ``build/firmware/<node>/wnc_app_config.h`` was generated before.

    Returns
    -------
    pathlib.Path
        The installed extension.
    """
    cfg_dir = ROOT / "build" / "firmware" / node
    if not (cfg_dir / "wnc_app_config.h").is_file():
        raise SystemExit(f"{cfg_dir}/wnc_app_config.h missing: run make firmware-app first")
    out = ROOT / "build" / "node" / node
    out.mkdir(parents=True, exist_ok=True)
    includes = [*INCLUDE_DIRS, APP, HOST, cfg_dir, NODE_SOURCE.parent]
    objects = []
    for src in [NODE_SOURCE, *FIRMWARE_SOURCES, *sorted(CORE.glob("*.c"))]:
        obj = out / f"{src.stem}.o"
        cmd = [*host_cc(), *CORE_FLAGS, *FIRMWARE_DEFINES, *(f"-I{d}" for d in includes)]
        subprocess.run([*cmd, "-c", str(src), "-o", str(obj)], check=True)
        objects.append(str(obj))
    ffi = FFI()
    ffi.cdef(node_cdef())
    ffi.set_source(
        module_name(node),
        '#include "_host_node.h"\n',
        include_dirs=[str(d) for d in includes],
        extra_objects=objects,
        extra_compile_args=["-O2", "-Wall", "-Wextra", *FIRMWARE_DEFINES],
    )
    built = Path(ffi.compile(tmpdir=str(out / "cffi"), verbose=False))
    return install_extension(built, Path(__file__).parent)


if __name__ == "__main__":
    for name in sys.argv[1:]:
        print(f"built {build(name).relative_to(ROOT)}", file=sys.stderr)
