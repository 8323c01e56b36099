"""Print the delay simulator's error vs step on x'(t) = −x(t − 1), x = 1 on [−1, 0], t in [0, 8].

The exact solution comes from the method of steps with exact polynomial integration (as in
``tests/plants/test_simulator_convergence.py``, which asserts the order; this script prints the
numbers quoted in ``docs/benchmarks.md``). The unit delay is split between the command (τ1) and
the measurement (τ2) path; the controller is the static block u = −ψ, or the same law as a
sampled callback (zero-order hold).

Run: ``.venv/bin/python bench/plants/convergence.py``
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import Polynomial

from plants.sim_linear import LinearPlant
from plants.simulator import simulate

HORIZON = 8
DTS_S = [1 / 8, 1 / 16, 1 / 32, 1 / 64]
GAIN = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), -np.eye(1))


def exact(t: np.ndarray) -> np.ndarray:
    """Method of steps: on [n, n+1], x(t) = x(n) − ∫_n^t x(s − 1) ds."""
    pieces = [Polynomial([1.0])]
    for n in range(HORIZON):
        anti = pieces[-1](Polynomial([-1.0, 1.0])).integ()
        pieces.append(pieces[-1](float(n)) - (anti - anti(float(n))))
    idx = np.clip(np.ceil(t).astype(int), 1, HORIZON)
    return np.array([pieces[i](ti) for i, ti in zip(idx, t, strict=True)])


def main() -> None:
    """Print one row per configuration: max error at each dt and the fitted order."""
    plant = LinearPlant([[0.0]], [[1.0]])
    cases = {
        "state-space u=-psi, tau1=0, tau2=1": (0.0, GAIN),
        "state-space u=-psi, tau1=0.5, tau2=0.5": (0.5, GAIN),
        "state-space u=-psi, tau1=1, tau2=0": (1.0, GAIN),
        "sampled callback (ZOH), tau1=tau2=0.5": (0.5, lambda t, psi: -psi),
    }
    print("| case | " + " | ".join(f"dt=1/{round(1 / d)}" for d in DTS_S) + " | fitted order |")
    print("|---|" + "---|" * (len(DTS_S) + 1))
    for label, (tau1, ctrl) in cases.items():
        errs = []
        for dt in DTS_S:
            r = simulate(
                plant,
                np.ones(1),
                float(HORIZON),
                dt,
                tau1_s=tau1,
                tau2_s=1.0 - tau1,
                controller=ctrl,
                u_history=-1.0,
            )
            errs.append(float(np.max(np.abs(r.x[:, 0] - exact(r.t)))))
        order = np.polyfit(np.log(DTS_S), np.log(errs), 1)[0]
        print(f"| {label} | " + " | ".join(f"{e:.2e}" for e in errs) + f" | {order:.2f} |")


if __name__ == "__main__":
    main()
