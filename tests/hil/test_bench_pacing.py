"""The bench link of a simulated board carries one sensor vector at a time (hil/board_node.py).

A co-simulation samples its plant every step (0.1 ms for the PMSM); a bench UART at 250 kbaud
needs ~1 ms per vector. Queued naively, the vectors pile up without end, each older than the
last (this made the PMSM node on the simulated Uno lose a third of its uplink cycles, and later
overflow the harness's input queue). Paced, the board always gets the newest values the link
can carry.
"""

from __future__ import annotations

from ground.protocol.core import Decoder, FrameKind
from ground.protocol.node_config import load_node_config
from hil.board_node import BoardNode, firmware_elf


def test_sensor_vectors_are_paced_to_the_link_and_stay_fresh() -> None:
    cfg = load_node_config("pmsm")
    node = BoardNode(cfg, "uno", firmware_elf("uno", "pmsm"))
    step_s, n = 1e-4, 5000  # 0.5 s at the PMSM co-simulation's step
    pending = []
    dec = Decoder()
    ages_s = []
    for j in range(n):
        t = j * step_s
        # A ramp whose value is its own timestamp (ms): the uplink tells when it was measured.
        node.sensors_in([1e3 * t] * len(cfg.measured))
        pending.append(node.board.uart_pending("0"))
        for t_f, frame in node.advance(t + step_s).radio:
            for f in dec.push(frame):
                # The transmitter samples at the cycle start and sends slot 0 right away.
                if f.kind == FrameKind.SLOT and f.slot == 0 and f.repeat == 0 and t_f > 0.1:
                    ages_s.append(t_f - f.value / 1e3)
    vector_bytes = len(node._bench.sensor_frames([0.0] * len(cfg.measured)))
    assert max(pending) <= vector_bytes  # the harness never holds more than one vector
    sent = n - node.sensor_vectors_skipped
    # One vector per UART time of a vector (simavr: 11 bit times per byte), give or take a step.
    vector_s = vector_bytes * 11 / cfg.bench_baud
    expected = n * step_s / vector_s
    assert abs(sent - expected) <= 0.1 * expected, (sent, expected)
    # What the board sends up is fresh: at most the vector's own UART time, one step of
    # waiting, the decode of a vector that ends < 600 us before a tick deferred past it
    # (bsp_avr.c) and the uplink frame's UART time old. A deferred vector is decoded after the
    # tick that samples, which then holds the vector before it: one vector period (its UART
    # time and a step) older. 2.54 ms measured, every cycle, when the vectors' phase missed the
    # deferral window; 3.50 ms with the image built with -flto (issue 16: a shorter start-up
    # moves the tick's phase against the 0.1 ms steps into it). (Paced by simavr's 64-byte input
    # buffer instead, ages were 2.3-5.0 ms; unpaced, the queue grew by ~0.9 ms per 0.1 ms step:
    # ages of seconds after 0.5 s.)
    frame_s = 24 * 11 / cfg.radio_baud
    assert len(ages_s) >= 10
    bound_s = 2 * (vector_s + step_s) + 600e-6 + frame_s
    assert 0.0 < min(ages_s) and max(ages_s) <= bound_s, ages_s
