"""The in-place per-tick methods of the binding (the ground node's path) give what the plain
methods give: same releases, same reconstruction, bit for bit, on one link driven end to end."""

from __future__ import annotations

import numpy as np

from ground.protocol.core import (
    RX_FLAG_COMPLETE,
    LinkConfig,
    Mode,
    Receiver,
    Reconstructor,
    Transmitter,
)


def test_in_place_release_and_reconstruction_match_the_plain_methods() -> None:
    cfg = LinkConfig(n_signals=3, slot_ticks=50, repeats=2, link_id=1, sysid=1, compid=1)
    tx = Transmitter(cfg, t0=0)
    plain, fast = Receiver(cfg), Receiver(cfg)
    rec_plain = Reconstructor(3, cfg.cycle_ticks)
    rec_fast = Reconstructor(3, cfg.cycle_ticks)
    pushed = evaluated = 0
    for now in range(0, 40 * cfg.cycle_ticks, 25):
        t = now / 1000.0
        frame = tx.tick(now, [np.sin(t), t * t, 1.0 - t])
        if frame is not None:
            plain.push_bytes(now, frame)
            fast.push_bytes(now, frame)
        a = plain.tick(now)
        b = fast.tick_in_place(now)
        assert (a is None) == (b is None)
        if a is not None and b is not None:
            assert (a.cycle, a.t_release, a.flags) == b
            if a.flags & RX_FLAG_COMPLETE:
                rec_plain.push(a.t_release, a.values)
                rec_fast.push_released(fast)
                pushed += 1
        if pushed >= 3:
            for mode in Mode:
                values, stale = rec_plain.eval(mode, now)
                assert rec_fast.eval_in_place(mode, now) == stale
                assert np.array_equal(rec_fast.values, values)
                evaluated += 1
    assert pushed > 20 and evaluated > 100
    assert plain.counters == fast.counters
