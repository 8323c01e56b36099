"""Downlink delay attribution on a bursty link (the release is matched to the cycle it carried).

The plant-side firmware reports its receiver's counters; the co-simulation used to take the
k-th release as cycle k − 1, which is wrong after a resynchronization (the receiver re-locks on
a later cycle and skips the ones in between). On a Gilbert–Elliott link that gave
sample-to-release delays of −0.055 s (= 0.035 s − 3 cycles). The node now names the cycle it
released (``EmulatedNode.released_cycle``); no release can precede its own sampling by the
protocol (release ≥ sample + one cycle).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from scenarios.registry import ScenarioOptions, get_scenario

#: Gilbert–Elliott bursts that make the command receiver resynchronize within a few seconds
#: (every transmission in the bad state is lost; seed 1 of the scenario).
BURSTY = {"ge_p_good_to_bad": 0.05, "ge_p_bad_to_good": 0.2}


@pytest.fixture(scope="module")
def downlink(tmp_path_factory: pytest.TempPathFactory) -> dict:
    out: Path = tmp_path_factory.mktemp("lossy")
    res = get_scenario("quadrotor-climb").run(
        out, ScenarioOptions(duration_s=10.0, write=False, radio=BURSTY)
    )
    return res.metrics["delays"]["downlink"]


def test_no_release_precedes_its_cycle(downlink: dict) -> None:
    assert downlink["incomplete_fraction"] > 0.1  # the link is lossy enough to matter
    s2r = downlink["sample_to_release_actual"]
    assert s2r["n"] == downlink["released"]  # every release matched to a sampled cycle
    assert s2r["min_s"] >= downlink["cycle_s"] - 1e-9
