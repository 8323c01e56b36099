"""Typed warnings and errors of the delay-system analysis (issue 14).

An analysis function that cannot certify its answer returns the answer together with an
:class:`AnalysisWarning` (never silently); a contradiction between two independent methods is an
error (:class:`MethodDisagreementError`), and a norm of an unstable loop is refused
(:class:`UnstableLoopError`). The CLI prints the warnings and carries them in its JSON as
``"warnings": [{"code": ..., "message": ...}, ...]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = [
    "AnalysisWarning",
    "MethodDisagreementError",
    "UnstableLoopError",
    "WarningCode",
]

#: ``roots_not_certified``: the rightmost-root set could not be confirmed (discretizations N and
#: 2N disagree up to the largest N, or the argument-principle count differs);
#: ``multiple_root``: a root of multiplicity > 1 (its accuracy is only ``ε^{1/m}``);
#: ``peak_at_grid_edge``: an H∞ peak sits at the top of the frequency grid (the supremum may lie
#: beyond it); ``sweep_unresolved``: a frequency sweep ran out of its point budget;
#: ``degenerate_crossing``: the first root on the imaginary axis touches it without crossing;
#: ``method_missed_crossing``: one margin method missed a crossing the others confirmed.
WarningCode = Literal[
    "roots_not_certified",
    "multiple_root",
    "peak_at_grid_edge",
    "sweep_unresolved",
    "degenerate_crossing",
    "method_missed_crossing",
]


@dataclass(frozen=True)
class AnalysisWarning:
    """A result that is returned but not certified, with the reason in one sentence.

    Attributes
    ----------
    code : str
        One of :data:`WarningCode`.
    message : str
        What could not be certified and why (one sentence, for a user).
    """

    code: WarningCode
    message: str

    def to_json(self) -> dict[str, str]:
        """``{"code": ..., "message": ...}``."""
        return {"code": self.code, "message": self.message}


class MethodDisagreementError(RuntimeError):
    """Two independent methods gave different answers for the same quantity."""


class UnstableLoopError(ValueError):
    """A norm was requested for a loop that is not stable (the norm is infinite)."""
