"""Tower crane with three approximate PIDs (thesis ch. 3): model, derivation, accuracy test."""

from plants.crane.model import Crane

__all__ = ["Crane"]
