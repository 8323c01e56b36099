"""The emulated node is the firmware's board main loop on the host board (firmware/host/bsp_host.c,
``wnc_main_poll()``), so its UART layout matters as on a board:

- one shared UART (the Uno's, the default) and two UARTs (the Mega's, the PIC32's) give the same
  run in the ideal loop, frame for frame and value for value: the demultiplexer of the shared UART
  and the direct radio path of two UARTs hand the core receiver the same frames;
- bench SENSORS frames that arrive with the radio bytes reach the sensor values only on a shared
  UART (the firmware demultiplexes that UART only), as on the boards;
- the extension offers the co-simulation no side door into the application: it exports no
  ``wnc_app_*`` entry point except the report encoder hil/pty_board.py uses.
"""

from __future__ import annotations

import importlib

from emulator.node.emulated import EmulatedNode
from emulator.node.ideal_loop import run_loop
from ground.protocol.node_config import load_node_config
from hil.bench_link import BenchCodec

CFG = load_node_config("quadrotor")


def ramp(t: float) -> list[float]:
    return [2.0 + 1.5 * t, 6.0 - 0.5 * t]


def test_shared_and_separate_uarts_give_the_same_run() -> None:
    shared = run_loop(EmulatedNode(CFG, shared_uart=True), CFG, 1.5, ramp)
    separate = run_loop(EmulatedNode(CFG, shared_uart=False), CFG, 1.5, ramp)
    assert len(shared.actuators) > 200
    assert shared.actuators == separate.actuators
    assert [(r.t_release, r.values) for r in shared.released] == [
        (r.t_release, r.values) for r in separate.released
    ]
    assert any(r.complete for r in shared.released)


def test_bench_frames_on_the_radio_stream_count_only_on_a_shared_uart() -> None:
    values = [0.5, -1.25, 2.0, 0.125, 100.0, 250.0]  # exact in float32
    frames = BenchCodec(CFG).sensor_frames(values)
    for shared, expected in ((True, values), (False, [0.0] * len(values))):
        node = EmulatedNode(CFG, shared_uart=shared)
        node.radio_in(frames)
        assert [float(v) for v in node._app.measured] == expected, shared
        node.sensors_in(values)  # the bench UART itself always works
        assert [float(v) for v in node._app.measured] == values, shared


def test_extension_has_no_side_door_into_the_app() -> None:
    lib = importlib.import_module(f"emulator.node._app_{CFG.plant}").lib
    app_calls = sorted(name for name in dir(lib) if name.startswith("wnc_app_"))
    assert app_calls == ["wnc_app_bench_report"]
    assert {"wncn_init", "wncn_tick", "wncn_radio_in", "wncn_sensors_in"} <= set(dir(lib))
