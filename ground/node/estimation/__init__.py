"""State estimation on the ground node: Kalman and unscented filters (filterpy) between the
release of a measured vector and its reconstruction (:mod:`ground.node.estimation.stage`)."""

from ground.node.estimation.filters import CycleFilter, KfFilter, UkfFilter
from ground.node.estimation.inputs import AppliedInputs
from ground.node.estimation.model import CycleModel, cycle_model, measurement_variance
from ground.node.estimation.stage import (
    ESTIMATORS,
    EstimatorStage,
    EstimatorStats,
    adc_full_scale,
    estimator_stage,
)

__all__ = [
    "ESTIMATORS",
    "AppliedInputs",
    "CycleFilter",
    "CycleModel",
    "EstimatorStage",
    "EstimatorStats",
    "KfFilter",
    "UkfFilter",
    "adc_full_scale",
    "cycle_model",
    "estimator_stage",
    "measurement_variance",
]
