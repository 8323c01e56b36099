"""Discrete-time realization of a designed multi-delay controller ``u = K ψ + G(s, z_1, z_2) ω``.

``G = Σ_k z^k (C_k (sI − A_w)^{-1} B_w + D_k)`` (the form produced by
:mod:`ground.controller.decoupling` and stored in controller files) becomes

* one discrete state-space block for the shared rational state ``w``, discretized with a
  zero-order hold (python-control ``sample_system(method="zoh")``): the external commands of the
  thesis are steps (§3.2.11, §4.4, §6.3.3), held between ticks, for which ZOH is exact at the
  sample instants (Tustin would add a half-tick phase error and ringing on steps);
* one ring buffer per delay power ``z^k``, of ``Σ_j k_j τ_j / dt`` ticks (the delays must be
  integer multiples of the tick, as they are by construction of the synchronization protocol,
  ``τ = 3(n_s+1)T_s``; otherwise :class:`ValueError`).

:meth:`RuntimeController.step` does O(1) work per tick (independent of the delay lengths) and
allocates nothing: the whole tick is one product of a stacked matrix with ``[ψ; w; ω]`` written
into a preallocated array with ``np.dot(..., out=)`` (``np.matmul`` with ``out=`` still allocates
an internal buffer, measured with tracemalloc), and the ring rows are pre-built views.

Examples
--------
>>> import numpy as np
>>> from ground.controller.runtime import RuntimeController
>>> rc = RuntimeController(K=np.zeros((1, 1)), A_w=np.array([[-1.0]]), B_w=np.array([[1.0]]),
...     outputs={(0, 0): (np.array([[1.0]]), np.array([[0.0]]))}, basis_s=(0.1, 0.2), dt_s=0.01)
>>> float(rc.step(np.zeros(1), np.ones(1))[0])
0.0
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "RuntimeController",
    "delay_ticks",
    "plant_step_check",
    "realize_delay_rational",
    "step_check",
]

Array = NDArray[np.float64]

#: Tolerance (in ticks) for accepting a delay as an integer multiple of the tick.
TICK_TOL = 1e-6


def delay_ticks(delay_s: float, dt_s: float) -> int:
    """Number of ticks of a delay that must be an integer multiple of ``dt_s``.

    Parameters
    ----------
    delay_s : float
        The delay, in s.
    dt_s : float
        Controller tick, in s.

    Returns
    -------
    int
        ``delay_s / dt_s``, rounded.

    Raises
    ------
    ValueError
        If ``delay_s / dt_s`` is not an integer (within :data:`TICK_TOL`) or is negative.
    """
    q = delay_s / dt_s
    n = round(q)
    if abs(q - n) > TICK_TOL or n < 0:
        raise ValueError(
            f"delay {delay_s!r} s is not a non-negative integer multiple of the tick {dt_s!r} s "
            f"({q:.6g} ticks); choose a rate with τ/dt integral"
        )
    return int(n)


class RuntimeController:
    """Tick-by-tick controller ``u_k = K ψ_k + Σ_k (C_k w + D_k ω)`` delayed by ``z^k``.

    Parameters
    ----------
    K : array_like
        Static feedback ``m × q``.
    A_w, B_w : array_like
        Continuous-time shared state of the precompensator (``n_w × n_w``, ``n_w × p``).
    outputs : mapping
        Delay exponent tuple → ``(C_k, D_k)`` (``m × n_w``, ``m × p``).
    basis_s : sequence of float
        Delays ``(τ_1, τ_2)`` the exponents refer to.
    dt_s : float
        Controller tick.

    Notes
    -----
    ``ψ_k`` is the measurement as received at tick ``k`` (already delayed by the network);
    ``ω_k`` is the command at tick ``k``, held until the next tick.
    """

    def __init__(
        self,
        K: ArrayLike,
        A_w: ArrayLike,
        B_w: ArrayLike,
        outputs: Mapping[tuple[int, ...], tuple[ArrayLike, ArrayLike]],
        basis_s: Sequence[float],
        dt_s: float,
    ) -> None:
        import control  # lazy: python-control takes seconds to import

        if dt_s <= 0:
            raise ValueError("dt_s must be positive")
        self.dt_s = float(dt_s)
        self.K = np.ascontiguousarray(np.atleast_2d(np.asarray(K, dtype=float)))
        A_w = np.atleast_2d(np.asarray(A_w, dtype=float))
        B_w = np.asarray(B_w, dtype=float)
        B_w = B_w if B_w.ndim == 2 else B_w.reshape(A_w.shape[0], -1)
        if A_w.shape != (A_w.shape[0], A_w.shape[0]) or B_w.shape[0] != A_w.shape[0]:
            raise ValueError(f"inconsistent shapes A_w{A_w.shape}, B_w{B_w.shape}")
        m, q = self.K.shape
        p = B_w.shape[1]
        nw = A_w.shape[0]
        if nw:
            sysd = control.sample_system(
                control.ss(A_w, B_w, np.zeros((1, nw)), np.zeros((1, p))), dt_s, method="zoh"
            )
            self.Ad = np.ascontiguousarray(sysd.A)
            self.Bd = np.ascontiguousarray(sysd.B)
        else:
            self.Ad = np.zeros((0, 0))
            self.Bd = np.zeros((0, p))
        self.m, self.p, self.q, self.n_w = m, p, q, nw
        self.ticks: list[int] = []
        self._C: list[Array] = []
        self._D: list[Array] = []
        for k, (Ck, Dk) in sorted(outputs.items()):
            delay = float(np.dot(k, basis_s))
            self.ticks.append(delay_ticks(delay, dt_s))
            self._C.append(np.ascontiguousarray(np.asarray(Ck, dtype=float).reshape(m, nw)))
            self._D.append(np.ascontiguousarray(np.asarray(Dk, dtype=float).reshape(m, p)))
        # One tick is one matrix-vector product: z = [ψ; w; ω] (w lives inside z) and
        # r = M z = [u_now; y_1; ...; y_J; w_next], where u_now = K ψ + Σ_{n_k = 0} (C_k w + D_k ω)
        # and y_j = C_j w + D_j ω is the output of the j-th delayed term, written into its ring
        # and added to u n_j ticks later. Ten small numpy calls per tick become about six: the
        # per-call overhead, not the arithmetic, was the cost (bench/cosim/bench_cosim.py).
        delayed = [j for j, n in enumerate(self.ticks) if n > 0]
        n_rows = m * (1 + len(delayed)) + nw
        M = np.zeros((n_rows, q + nw + p))
        M[:m, :q] = self.K
        for j, n in enumerate(self.ticks):
            if n == 0:
                M[:m, q : q + nw] += self._C[j]
                M[:m, q + nw :] += self._D[j]
        for b, j in enumerate(delayed, start=1):
            M[b * m : (b + 1) * m, q : q + nw] = self._C[j]
            M[b * m : (b + 1) * m, q + nw :] = self._D[j]
        w0 = m * (1 + len(delayed))
        M[w0:, q : q + nw] = self.Ad
        M[w0:, q + nw :] = self.Bd
        self._M = np.ascontiguousarray(M)
        self._z = np.zeros(q + nw + p)
        self._r = np.zeros(n_rows)
        self._z_psi, self._w, self._z_omega = self._z[:q], self._z[q : q + nw], self._z[q + nw :]
        self._u = self._r[:m]
        self._r_w = self._r[w0:]
        # Per delayed term: its rows of r, delay [ticks] and ring rows (pre-sliced views).
        self._rings = [np.zeros((self.ticks[j], m)) for j in delayed]
        self._terms = [
            (self._r[b * m : (b + 1) * m], self.ticks[j], [ring[i] for i in range(ring.shape[0])])
            for b, (j, ring) in enumerate(zip(delayed, self._rings, strict=True), start=1)
        ]
        self._idx = [0] * len(delayed)

    def reset(self) -> None:
        """Zero the state and the delay lines (forced response from rest, as designed)."""
        self._w[:] = 0.0
        for ring in self._rings:
            ring[:] = 0.0
        self._idx = [0] * len(self._rings)

    def step(self, psi: Array, omega: Array) -> Array:
        """Advance one tick and return ``u_k`` (a view of an internal buffer; copy to keep).

        Parameters
        ----------
        psi : ndarray, shape (q,)
            Received measurement at this tick (float64).
        omega : ndarray, shape (p,)
            External command at this tick (float64).

        Returns
        -------
        ndarray, shape (m,)
            Command to transmit. Cost O(m·q + Σ_k m·(n_w + p) + n_w·(n_w + p)), no allocation.
        """
        # (``a[...] = b`` copies in place without a temporary, faster than np.copyto here)
        self._z_psi[...] = psi
        self._z_omega[...] = omega
        np.dot(self._M, self._z, out=self._r)
        u, idx, terms = self._u, self._idx, self._terms
        for j in range(len(terms)):  # (enumerate would allocate a tuple per term)
            y, n, rows = terms[j]
            i = idx[j]
            row = rows[i]
            np.add(u, row, out=u)  # value written n ticks ago
            row[...] = y
            i += 1
            idx[j] = 0 if i == n else i
        self._w[...] = self._r_w
        return u

    @classmethod
    def load(cls, path: str, dt_s: float | None = None) -> RuntimeController:
        """Load a controller file (:func:`ground.controller.controller_file.load`) and realize it.

        Parameters
        ----------
        path : str or pathlib.Path
            Controller file written by ``wnc design``.
        dt_s : float, optional
            Tick (default ``1/rate_hz`` of the file).
        """
        from ground.controller.controller_file import load

        return cls.from_controller_file(load(path), dt_s)

    @classmethod
    def from_controller_file(cls, data: object, dt_s: float | None = None) -> RuntimeController:
        """Build from a :class:`~ground.controller.controller_file.ControllerFile`.

        Parameters
        ----------
        data : ControllerFile
            The loaded controller file (its ``realization`` block is used).
        dt_s : float, optional
            Tick (default ``1/rate_hz`` of the file).
        """
        from ground.controller.controller_file import ControllerFile

        if not isinstance(data, ControllerFile):
            raise TypeError("expected a ControllerFile")
        r = data.realization
        outputs = {
            tuple(o["exponents"]): (np.asarray(o["C"]), np.asarray(o["D"])) for o in r["outputs"]
        }
        nw = len(r["A"])
        p = np.asarray(data.linear_model["C"]).shape[0]
        return cls(
            data.K,
            np.asarray(r["A"], dtype=float).reshape(nw, nw),
            np.asarray(r["B"], dtype=float).reshape(nw, p),
            outputs,
            (data.tau1_s, data.tau2_s),
            dt_s if dt_s is not None else 1.0 / data.rate_hz,
        )


def realize_delay_rational(
    G: object,
) -> tuple[Array, Array, dict[tuple[int, ...], tuple[Array, Array]]]:
    """State-space form ``(A_w, B_w, {k: (C_k, D_k)})`` of a proper delay-rational matrix.

    Column ``j`` of ``G`` is ``Σ_k z^k n_{ij,k}(s)/d_{ij}(s)``. When all entries of a column
    share one denominator (as the decoupling formula produces), the column gets one
    controller-canonical block driven by ``ω_j`` whose output rows are the numerators (size
    ``deg d_j``); otherwise each entry gets its own block. Exact, but not minimal across
    columns. Used when the structured realization of :mod:`ground.controller.decoupling` does
    not apply (e.g. the quadrotor, whose decoupling matrix ``D*`` is singular).

    Parameters
    ----------
    G : DelayRationalMatrix
        The precompensator, ``m × p``
        (:class:`~ground.controller.delay_rational.DelayRationalMatrix`).

    Returns
    -------
    A_w, B_w : ndarray
        Shared state ``n_w × n_w`` and input matrix ``n_w × p``.
    outputs : dict
        Delay-exponent tuple → ``(C_k, D_k)`` (``m × n_w``, ``m × p``), as taken by
        :class:`RuntimeController`.

    Raises
    ------
    TypeError
        If ``G`` is not a :class:`~ground.controller.delay_rational.DelayRationalMatrix`.
    ValueError
        If an entry is improper or asks for prediction.
    """
    import scipy.linalg

    from ground.controller.decoupling import _companion
    from ground.controller.delay_rational import DelayRationalMatrix

    if not isinstance(G, DelayRationalMatrix):
        raise TypeError("expected a DelayRationalMatrix")
    if not G.is_realizable():
        raise ValueError("G is not realizable (improper part or prediction)")
    m, p = G.shape
    Block = tuple[Array, int, dict[tuple[int, ...], list[tuple[int, Array, float]]]]
    blocks: list[Block] = []
    for j in range(p):
        col = [G.entries[i][j] for i in range(m) if not G.entries[i][j].is_zero()]
        dens = [e.den / e.den[0] for e in col]
        shared = all(
            d.shape == dens[0].shape and np.allclose(d, dens[0], rtol=1e-13, atol=0) for d in dens
        )
        groups = [list(range(m))] if shared else [[i] for i in range(m)]
        for rows in groups:
            entries = [(i, G.entries[i][j]) for i in rows if not G.entries[i][j].is_zero()]
            if not entries:
                continue
            den = entries[0][1].den
            Ah, _, _ = _companion(np.ones(1), den, 0)
            outs: dict[tuple[int, ...], list[tuple[int, Array, float]]] = {}
            for i, e in entries:
                for k, num in e.terms.items():
                    # numerator read off the shared companion state: c ξ + d ω
                    c, d = _companion(num, den, 0)[2][0]
                    outs.setdefault(k, []).append((i, c, d))
            blocks.append((Ah, j, outs))
    nw = sum(b[0].shape[0] for b in blocks)
    A_w = scipy.linalg.block_diag(*[b[0] for b in blocks]) if blocks else np.zeros((0, 0))
    B_w = np.zeros((nw, p))
    outputs = {k: (np.zeros((m, nw)), np.zeros((m, p))) for k in G.exponents()}
    off = 0
    for Ah, j, outs in blocks:
        N = Ah.shape[0]
        B_w[off + N - 1, j] = 1.0
        for k, items in outs.items():
            Ck, Dk = outputs[k]
            for i, c, d in items:
                Ck[i, off : off + N] += c
                Dk[i, j] += d
        off += N
    return A_w, B_w, outputs


def step_check(cf: object, t_end_s: float, dt_s: float | None = None) -> dict[str, float]:
    """Run the realized controller of a controller file against its linear delayed plant.

    Unit steps on each command in turn; the plant is discretized exactly (zero-order hold of
    the actuator input) and the delays are integer-tick look-backs. Returns the largest
    deviation of ``y_i`` from the designed ``h_i`` step response and the largest off-diagonal
    response, over all channels.

    Parameters
    ----------
    cf : ControllerFile
    t_end_s : float
        Simulated time per channel.
    dt_s : float, optional
        Tick (default ``1/rate_hz`` of the file).

    Returns
    -------
    dict
        ``{"dt_s", "diag_max_abs_err", "offdiag_max_abs"}``.
    """
    import control
    import scipy.linalg

    from ground.controller.controller_file import ControllerFile

    if not isinstance(cf, ControllerFile):
        raise TypeError("expected a ControllerFile")
    dt = 1.0 / cf.rate_hz if dt_s is None else float(dt_s)
    lm = cf.linear_model
    A, B, C, L = (np.asarray(lm[k], dtype=float) for k in ("A", "B", "C", "L"))
    n, m = B.shape
    p = C.shape[0]
    M = scipy.linalg.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * dt)
    Phi, Gam = M[:n, :n], M[:n, n:]
    tau_u = cf.tau1_s if cf.actuation == "tau1" else cf.tau2_s
    tau_psi = cf.tau2_s if cf.actuation == "tau1" else cf.tau1_s
    nu, npsi = delay_ticks(tau_u, dt), delay_ticks(tau_psi, dt)
    steps = round(t_end_s / dt)
    t = np.arange(steps) * dt
    diag_err, off = 0.0, 0.0
    for ch in range(p):
        rc = RuntimeController.from_controller_file(cf, dt)
        om = np.zeros(p)
        om[ch] = 1.0
        xs = np.zeros((steps, n))
        us = np.zeros((steps, m))
        x = np.zeros(n)
        for k in range(steps):
            xs[k] = x
            psi = L @ xs[k - npsi] if k >= npsi else np.zeros(L.shape[0])
            us[k] = rc.step(psi, om)
            x = Phi @ x + Gam @ (us[k - nu] if k >= nu else np.zeros(m))
        y = xs @ C.T
        sh = cf.design["shapes"][ch]
        _, ref0 = control.step_response(control.tf(sh["num"], sh["den"]), T=t)
        ref = np.zeros(steps)
        ref[nu:] = ref0[: steps - nu]
        diag_err = max(diag_err, float(np.abs(y[:, ch] - ref).max()))
        others = [i for i in range(p) if i != ch]
        if others:
            off = max(off, float(np.abs(y[:, others]).max()))
    return {"dt_s": dt, "diag_max_abs_err": diag_err, "offdiag_max_abs": off}


def plant_step_check(
    cf: object, amplitudes: Sequence[float], t_end_s: float, dt_s: float | None = None
) -> dict[str, object]:
    """Run the realized controller on the plant model itself (the plant library's RK4 delay
    simulator, nonlinear where the plant is), one command step at a time.

    The controller works in deviations from the file's operating point: it receives
    ``ψ(t − τ_ψ) − ψ̄`` and the plant gets ``ū + u``. Each response is divided by its step
    amplitude and compared with the designed ``h_i`` step response (what the linear design
    promises), so the numbers measure the nonlinearity and the sampling together.

    Parameters
    ----------
    cf : ControllerFile
        A designed controller with a trim (``cf.trim``) of the registered plant ``cf.plant``.
    amplitudes : sequence of float
        Step amplitude of each command (SI units of the performance outputs).
    t_end_s : float
        Simulated time per command.
    dt_s : float, optional
        Tick and integration step (default ``1/rate_hz``).

    Returns
    -------
    dict
        Per command: ``diag_max_err`` and ``offdiag_max`` (both normalized by the amplitude).
    """
    import control

    from ground.controller.controller_file import ControllerFile
    from plants.registry import get_plant
    from plants.simulator import simulate

    if not isinstance(cf, ControllerFile):
        raise TypeError("expected a ControllerFile")
    dt = 1.0 / cf.rate_hz if dt_s is None else float(dt_s)
    plant = get_plant(cf.plant)
    op = plant.trim(**dict(cf.trim.get("options", {})))
    tau_u = cf.tau1_s if cf.actuation == "tau1" else cf.tau2_s
    tau_psi = cf.tau2_s if cf.actuation == "tau1" else cf.tau1_s
    p = len(cf.design["shapes"])
    if len(amplitudes) != p:
        raise ValueError(f"need {p} amplitudes, got {len(amplitudes)}")
    out: dict[str, object] = {"dt_s": dt, "amplitudes": [float(a) for a in amplitudes]}
    diag, off = [], []
    for ch, amp in enumerate(amplitudes):
        rc = RuntimeController.from_controller_file(cf, dt)
        om = np.zeros(p)
        om[ch] = float(amp)

        def step(
            t_s: float, psi_delayed: Array, rc: RuntimeController = rc, om: Array = om
        ) -> Array:
            return op.u + rc.step(np.asarray(psi_delayed, dtype=float).ravel() - op.psi, om)

        res = simulate(
            plant, op.x, t_end_s, dt, tau1_s=tau_u, tau2_s=tau_psi, op=op, controller=step
        )
        y = (res.y - op.y) / float(amp)
        sh = cf.design["shapes"][ch]
        _, r0 = control.step_response(control.tf(sh["num"], sh["den"]), T=res.t)
        nu = delay_ticks(tau_u, dt)
        ref = np.zeros(res.t.size)
        ref[nu:] = r0[: res.t.size - nu]
        diag.append(float(np.abs(y[:, ch] - ref).max()))
        others = [i for i in range(p) if i != ch]
        off.append(float(np.abs(y[:, others]).max()) if others else 0.0)
    out["diag_max_err"] = diag
    out["offdiag_max"] = off
    return out
