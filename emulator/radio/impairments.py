"""Optional channel impairments: Gilbert-Elliott burst loss and its closed forms.

Two variants of the two-state (good ``G``, bad ``B``) channel, with a loss probability in each
state:

- :class:`GilbertElliott`, a discrete chain stepped once per data transmission on a link. Its
  stationary loss rate is ``(p_bg e_G + p_gb e_B) / (p_gb + p_bg)`` and its mean burst length
  ``1 / p_bg`` *transmissions*, so a burst's length in seconds depends on the traffic rate.
- :class:`TimeGilbertElliott`, a continuous-time chain with exponential sojourns of mean ``T_G``
  and ``T_B`` seconds: one state per network, shared by every frame on the air (data and ACKs).
  A frame of duration ``L`` overlaps a bad period with probability
  ``pi_B + pi_G (1 - exp(-L / T_G))``, ``pi_B = T_B / (T_G + T_B)``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["GilbertElliott", "TimeGilbertElliott"]


@dataclass
class GilbertElliott:
    """Two-state burst-loss chain for one directed link.

    Parameters
    ----------
    p_good_to_bad, p_bad_to_good : float
        Transition probabilities per step.
    loss_good, loss_bad : float
        Loss probability in each state.
    bad : bool
        Current state (``True`` = bad).

    Examples
    --------
    >>> ge = GilbertElliott(0.1, 0.4, 0.0, 1.0)
    >>> round(ge.stationary_loss(), 3)
    0.2
    """

    p_good_to_bad: float
    p_bad_to_good: float
    loss_good: float
    loss_bad: float
    bad: bool = False

    @property
    def enabled(self) -> bool:
        """``False`` when the chain can never lose a frame (the default parameter set)."""
        return self.p_good_to_bad > 0.0 or self.loss_good > 0.0

    def stationary_bad(self) -> float:
        """Stationary probability of the bad state, ``p_gb / (p_gb + p_bg)``."""
        total = self.p_good_to_bad + self.p_bad_to_good
        return 0.0 if total == 0.0 else self.p_good_to_bad / total

    def stationary_loss(self) -> float:
        """Stationary loss rate ``pi_B e_B + (1 - pi_B) e_G``."""
        pi_b = self.stationary_bad()
        return pi_b * self.loss_bad + (1.0 - pi_b) * self.loss_good

    def start_stationary(self, u: float) -> None:
        """Draw the initial state from the stationary law with the uniform ``u`` in [0, 1).

        Parameters
        ----------
        u : float
            A uniform draw in [0, 1); the state is bad when ``u`` is below the stationary
            probability of the bad state.
        """
        self.bad = u < self.stationary_bad()

    def step(self, u_transition: float, u_loss: float) -> bool:
        """Advance one transmission; return ``True`` if it is lost.

        Parameters
        ----------
        u_transition, u_loss : float
            Independent uniforms in [0, 1).
        """
        if self.bad:
            self.bad = not (u_transition < self.p_bad_to_good)
        else:
            self.bad = u_transition < self.p_good_to_bad
        return u_loss < (self.loss_bad if self.bad else self.loss_good)


class TimeGilbertElliott:
    """Continuous-time two-state channel: bursts measured in seconds, not in transmissions.

    The state alternates between good periods (exponential, mean ``mean_good_s``) and bad
    periods (exponential, mean ``mean_bad_s``), starting in the stationary law at ``t0_s``. The
    timeline is drawn lazily, as far as the queries need it, from ``uniform`` (a source of
    independent uniforms in [0, 1)), so the draws do not depend on the traffic.

    Parameters
    ----------
    mean_good_s, mean_bad_s : float
        Mean sojourn times, s (both > 0).
    loss_good, loss_bad : float
        Loss probability of a frame that lies in good periods only / overlaps a bad period.
    uniform : callable
        ``uniform()`` returns the next uniform draw.
    t0_s : float
        Start of the timeline, s.

    Examples
    --------
    >>> import random
    >>> ch = TimeGilbertElliott(0.3, 0.1, 0.0, 1.0, random.Random(1).random)
    >>> round(ch.stationary_bad(), 3), round(ch.p_overlaps_bad(0.0), 3)
    (0.25, 0.25)
    """

    def __init__(
        self,
        mean_good_s: float,
        mean_bad_s: float,
        loss_good: float,
        loss_bad: float,
        uniform: Callable[[], float],
        t0_s: float = 0.0,
    ) -> None:
        if not (0.0 < mean_good_s < math.inf and 0.0 < mean_bad_s < math.inf):
            raise ValueError("mean sojourn times must be finite and > 0")
        self.mean_good_s = float(mean_good_s)
        self.mean_bad_s = float(mean_bad_s)
        self.loss_good = float(loss_good)
        self.loss_bad = float(loss_bad)
        self._u = uniform
        self._bad_periods: deque[tuple[float, float]] = deque()  # (start, end), in time order
        # Stationary start (residual sojourns are memoryless): either a bad period from t0, or
        # none; in both cases the next period to draw is a good one.
        self._drawn_to = t0_s  # the timeline is known up to here
        if self._u() < self.stationary_bad():
            self._drawn_to = t0_s + self._exp(self.mean_bad_s)
            self._bad_periods.append((t0_s, self._drawn_to))
        self._next_is_good = True

    def _exp(self, mean_s: float) -> float:
        return -mean_s * math.log1p(-self._u())

    def stationary_bad(self) -> float:
        """Long-run fraction of time in the bad state, ``T_B / (T_G + T_B)``."""
        return self.mean_bad_s / (self.mean_good_s + self.mean_bad_s)

    def p_overlaps_bad(self, duration_s: float) -> float:
        """Probability that an interval of ``duration_s`` at a random time meets a bad period.

        Parameters
        ----------
        duration_s : float
            Interval length, s (>= 0).

        Returns
        -------
        float
            ``pi_B + pi_G (1 - exp(-duration_s / mean_good_s))``.
        """
        pi_b = self.stationary_bad()
        return pi_b + (1.0 - pi_b) * -math.expm1(-duration_s / self.mean_good_s)

    def bad_periods(self) -> list[tuple[float, float]]:
        """The bad periods drawn so far and not yet forgotten, ``(start_s, end_s)`` in order."""
        return list(self._bad_periods)

    def overlaps_bad(self, a_s: float, b_s: float) -> bool:
        """``True`` if ``[a_s, b_s]`` meets a bad period (draws the timeline up to ``b_s``).

        Parameters
        ----------
        a_s, b_s : float
            Interval, s, ``a_s <= b_s``, not before the last :meth:`forget_before`.
        """
        while self._drawn_to <= b_s:
            if self._next_is_good:
                self._drawn_to += self._exp(self.mean_good_s)
            else:
                start = self._drawn_to
                self._drawn_to = start + self._exp(self.mean_bad_s)
                self._bad_periods.append((start, self._drawn_to))
            self._next_is_good = not self._next_is_good
        for start, end in reversed(self._bad_periods):
            if end < a_s:
                break
            if start <= b_s:
                return True
        return False

    def frame_lost(self, a_s: float, b_s: float, u: float) -> bool:
        """Whether a frame on the air over ``[a_s, b_s]`` is lost, with the uniform ``u``.

        Parameters
        ----------
        a_s, b_s : float
            First and last bit of the frame, s.
        u : float
            A uniform draw in [0, 1), independent of the timeline.
        """
        return u < (self.loss_bad if self.overlaps_bad(a_s, b_s) else self.loss_good)

    def forget_before(self, t_s: float) -> None:
        """Drop the bad periods that end before ``t_s`` (no later query reaches them)."""
        periods = self._bad_periods
        while periods and periods[0][1] < t_s:
            periods.popleft()
