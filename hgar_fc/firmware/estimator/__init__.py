"""The firmware's state estimator (docs/estimator.md): ``Estimator`` turns raw ``SensorFrame``
fields into the ``Estimate`` the controllers fly on, and ``EstimatorStatus`` says how good it is."""

from hgar_fc.firmware.estimator.navigator import Estimator, EstimatorConfig
from hgar_fc.firmware.estimator.status import EstimatorFlag, EstimatorStatus

__all__ = ["Estimator", "EstimatorConfig", "EstimatorFlag", "EstimatorStatus"]
