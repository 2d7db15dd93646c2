"""One simulated HGAR: the plant, its sensors and the firmware, wired together.

Role: the part of the composition root shared by the in-process ``Simulation`` and the emulator
(``hgar_fc.app``): it builds the parameter registry (plant ``SIM_*`` + firmware + any extra
definitions such as the MAVLink layer's), the plant from ``SIM_*`` values, the sensor model with a
seeded generator, and the firmware; it reacts to ``SIM_*`` parameter changes by reconfiguring the
plant. Physics runs at 1 kHz (RK4, docs/model.md 4.5), the firmware at 500 Hz with its actuator
command
held in between; the two tick functions are what a scheduler's task table calls.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping

import numpy as np

from hgar_fc.airframe import HGAR, Airframe, Preset, preset
from hgar_fc.firmware.firmware import Firmware
from hgar_fc.firmware.parameters import (
    FIRMWARE_PARAM_DEFS,
    GAIN_PARAM_NAMES,
    PRESET_NAMES,
    apply_preset,
)
from hgar_fc.firmware.types import GeoOrigin
from hgar_fc.interfaces import ACTUATORS_SAFE, ActuatorCommand, SensorFrame
from hgar_fc.params import ParamDef, ParamRegistry
from hgar_fc.sim.params import SIM_PARAM_DEFS, PlantConfig
from hgar_fc.sim.plant import Plant
from hgar_fc.sim.sensors import Sensors
from hgar_fc.sim.state import PlantState
from hgar_fc.sim.wind import Wind

PHYSICS_RATE_HZ = 1000
FIRMWARE_RATE_HZ = 500
PHYSICS_DT_US = 1_000_000 // PHYSICS_RATE_HZ

DEFAULT_ORIGIN = GeoOrigin(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)
"""PX4 SITL's default home (Zurich), so that maps in ground stations look familiar."""

CONFIGURATIONS = ("air", "ground")

SENSOR_PROFILES: dict[str, dict[str, float]] = {
    "ideal": {"SIM_NOISE_EN": 0, "EKF_EN": 0},
    "noisy": {"SIM_NOISE_EN": 1, "EKF_EN": 1},
}
"""``--sensors`` / ``Simulation(sensors=...)``: "ideal" is the paper's full-state feedback on exact
sensors; "noisy" is how PX4 SITL starts: sensor noise and biases on, flying on the estimator."""


def apply_sensor_profile(registry: ParamRegistry, name: str) -> None:
    """Write the ``SENSOR_PROFILES`` entry ``name`` into ``registry`` (ValueError if unknown)."""
    profile = SENSOR_PROFILES.get(name)
    if profile is None:
        raise ValueError(f"sensors must be one of {tuple(SENSOR_PROFILES)}, not {name!r}")
    for param, value in profile.items():
        registry.set(param, value)


def build_registry(extra_defs: Iterable[ParamDef] = ()) -> ParamRegistry:
    """All parameters in a stable order: plant, firmware, then ``extra_defs``."""
    return ParamRegistry((*SIM_PARAM_DEFS, *FIRMWARE_PARAM_DEFS, *extra_defs))


class Vehicle:
    """Plant + sensors + firmware of one HGAR; ``firmware_tick`` and ``physics_tick`` advance it."""

    def __init__(
        self,
        registry: ParamRegistry,
        origin: GeoOrigin = DEFAULT_ORIGIN,
        seed: int = 0,
        configuration: str = "air",
        gains: str = "default",
        believed_payload_kg: float | None = None,
        airframe: Airframe = HGAR,
        yaw_rad: float = 0.0,
        gain_overrides: Mapping[str, float] | None = None,
    ) -> None:
        """``gains`` names the preset whose HGAR_<LOOP>_KP/KD are written; ``gain_overrides``
        (gain parameter name -> value: tuned gains from a parameter file or a caller) are written
        after it, so they win over the preset."""
        if configuration not in CONFIGURATIONS:
            raise ValueError(
                f"configuration must be one of {CONFIGURATIONS}, not {configuration!r}"
            )
        chosen: Preset = preset(gains)
        apply_preset(registry, chosen)
        for index, name in PRESET_NAMES.items():
            if name == chosen.name:
                registry.set("HGAR_GAIN_PRESET", index)
        overrides = dict(gain_overrides or {})
        for name in overrides:
            if name not in GAIN_PARAM_NAMES:
                raise ValueError(f"{name} is not a gain parameter ({', '.join(GAIN_PARAM_NAMES)})")
        registry.set_all(overrides)
        self.preset = chosen
        self.registry = registry
        self.origin = origin
        # The preset's rotor constants (PHYSICAL_ROTOR) describe the real vehicle: the plant and
        # the firmware both use them.
        airframe = dataclasses.replace(airframe, rotor=chosen.rotor)
        self.airframe = airframe
        self.rng = np.random.default_rng(seed)
        self.config = PlantConfig.from_params(registry)
        self.plant = Plant(self.config, airframe=airframe)
        self.state: PlantState = self.plant.initial_state(configuration, yaw_rad)
        self.sensors = Sensors(
            self.config, origin.lat_deg, origin.lon_deg, origin.alt_amsl_m, self.rng, airframe
        )
        # the wind has its own stream (spawned from the seed), so turning it on leaves the
        # sensor noise sequence of a seed unchanged
        self.wind = Wind(self.config, self.rng.spawn(1)[0])
        belief = self.config.payload_kg if believed_payload_kg is None else believed_payload_kg
        self._boot = (configuration, yaw_rad, belief)
        self.firmware = Firmware(registry, origin, airframe, rotor=chosen.rotor, payload_kg=belief)
        self.command: ActuatorCommand = ACTUATORS_SAFE
        self.frame: SensorFrame | None = None
        registry.subscribe("SIM_", self._on_sim_param)

    def reboot(self) -> Firmware:
        """Reboot as SITL does: the plant back to its boot state (on the ground, in its start
        configuration, at home), fresh sensors and a fresh firmware; parameters and the stored
        plans persist (PX4 keeps both in storage). Returns the new firmware (the caller's facade).
        The sensor generator continues its sequence, so a seeded run stays reproducible."""
        configuration, yaw_rad, belief = self._boot
        plans = self.firmware.store.plans()
        self.firmware.detach()
        self.state = self.plant.initial_state(configuration, yaw_rad)
        origin = self.origin
        self.sensors = Sensors(
            self.config, origin.lat_deg, origin.lon_deg, origin.alt_amsl_m, self.rng, self.airframe
        )
        self.firmware = Firmware(
            self.registry, origin, self.airframe, rotor=self.preset.rotor, payload_kg=belief
        )
        for mission_type, items in plans.items():
            self.firmware.store.replace(mission_type, items)
        self.command = ACTUATORS_SAFE
        self.frame = None
        return self.firmware

    def _on_sim_param(self, name: str, value: float) -> None:
        """A ground station changed the simulated world: rebuild the plant configuration."""
        self.config = PlantConfig.from_params(self.registry)
        self.plant.reconfigure(self.config)
        self.sensors.reconfigure(self.config)
        self.wind.reconfigure(self.config)

    def firmware_tick(self, t_us: int) -> None:
        """Sample the sensors and run one firmware update (500 Hz task)."""
        self.frame = self.sensors.sample(self.state, t_us)
        self.command = self.firmware.update(self.frame, t_us)

    def physics_tick(self, t_us: int) -> None:
        """Advance the plant by one physics step with the held actuator command (1 kHz task)."""
        dt_s = PHYSICS_DT_US * 1e-6
        self.state = self.plant.step(self.state, self.command, dt_s, self.wind.step(dt_s))
