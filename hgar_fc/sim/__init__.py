"""The simulated HGAR plant: the physical truth the firmware flies (docs/model.md 1-4, 6-7).

Role: ``Plant.step(state, cmd, dt_s)`` advances a frozen ``PlantState`` under an
``ActuatorCommand``; ``Sensors.sample(state, t_us)`` turns it into the ``SensorFrame`` the firmware
sees. ``SIM_PARAM_DEFS`` declares the plant's parameters and ``PlantConfig.from_params`` reads them.
This package never imports the firmware (docs/architecture.md 5).
"""

from hgar_fc.sim.params import SIM_PARAM_DEFS, PlantConfig
from hgar_fc.sim.plant import CONFIGURATIONS, DEFAULT_DT_S, Plant
from hgar_fc.sim.sensors import Sensors
from hgar_fc.sim.state import PlantState

__all__ = [
    "CONFIGURATIONS",
    "DEFAULT_DT_S",
    "SIM_PARAM_DEFS",
    "Plant",
    "PlantConfig",
    "PlantState",
    "Sensors",
]
