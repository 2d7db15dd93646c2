"""The simulated HGAR: composes rotors, arms, rigid body, contact, wheels, battery and payload.

Role: ``Plant.step(state, cmd, dt_s)`` advances the true state by one fixed step (RK4, 1 ms by
default, docs/model.md 4.5). It is pure given the plant's configuration: no clock, no random
numbers,
no I/O, and the input state is a frozen value. Order within one step:

1. payload: the carried mass follows SIM_PAYLOAD_KG while the gripper is closed, 0 while open;
   a change moves the CG state by R * delta_r_cg (docs/model.md 3.2, ``payload.py``);
2. rotors: clamp, optional lag solved exactly, sampled at the RK4 nodes (``rotors.py``);
3. arms: eq. 46 with stops and locks (``arms.py``), giving beta at the nodes;
4. body: while landed, lift-off if the vertical thrust exceeds m g, otherwise the ground model
   (``wheels.py``, docs/model.md 7.2); in flight, the 6-DOF RK4 of docs/model.md 4.1-4.2
   (``rigid_body.py``) and touchdown (``contact.py``, docs/model.md 4.4); the wind (``wind.py``,
   passed in, so the step stays pure) enters the drag on the airspeed in flight, and on the
   wheels as the along-track force K_f,x (w . e_heading) (docs/estimator.md 3);
5. battery: momentum-theory load at mid-step (``battery.py``, docs/model.md 3.4).

Injected faults: SIM_MOT_FAIL stops one rotor (step 2), SIM_ARM_JAM holds one arm at its angle
whatever the thrust (step 3), SIM_BAT_FAIL = cut removes all power: the rotors spin down, the
wheel drives give no torque and the pack's terminals read 0 V, 0 A (steps 2, 5).

Mass properties, the rotor geometry relative to the CG and the ground constants are cached per
payload value; the Table II polynomials are never evaluated in the step.

Two paths (docs/performance.md 4): this module is the specification of the step. On the compiled
path a ``Plant`` runs the typed kernel ``plant_typed.PlantKernel`` instead (``self.step`` is
its ``step``): the same equations in C doubles, in the same floating-point order, so the same
result bit for bit; ``Plant.step`` below stays what the docs explain and the tests read.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from hgar_fc.airframe import HGAR, Airframe, MassProperties, mass_properties
from hgar_fc.frames import level_quat, yaw_of_level_quat
from hgar_fc.interfaces import ActuatorCommand, Quad, Vec3
from hgar_fc.sim.arms import ArmModel, step_arm
from hgar_fc.sim.battery import BatteryModel
from hgar_fc.sim.contact import lifts_off, touchdown_body, touches_down
from hgar_fc.sim.params import BatteryFault, PlantConfig
from hgar_fc.sim.payload import carried_payload_kg, shifted_cg_position
from hgar_fc.sim.rigid_body import CALM, Body, BodyDynamics, Wrench, body_dynamics
from hgar_fc.sim.rotors import (
    ZERO_QUAD,
    RotorGeometry,
    clamp_commands,
    lag_nodes,
    level_wrench,
    rotor_geometry,
    rotor_wrench,
)
from hgar_fc.sim.state import PlantState
from hgar_fc.sim.wheels import GroundModel
from hgar_fc.typed_kernel import TypedKernelBound, find_typed_kernel

DEFAULT_DT_S = 1e-3
"""Integration step of docs/model.md 4.5 [s]."""

CONFIGURATIONS = ("ground", "air")
"""Names accepted by ``Plant.initial_state``: arms folded and locked, or locked flat."""

_ALL_TRUE = (True, True, True, True)

_PAYLOAD_CACHE_SIZE = 64
"""Distinct payload values kept; SIM_PAYLOAD_KG takes few values in a run."""

_typed_kernel = find_typed_kernel("hgar_fc.sim.plant_typed")
"""The typed kernel of ``Plant.step`` on the compiled path, None on the pure-Python path."""


@dataclass(frozen=True)
class PayloadModels:
    """Everything that depends on the carried payload, built once per payload value."""

    mass_props: MassProperties
    body: BodyDynamics
    rotors: RotorGeometry
    ground: GroundModel


class Plant(TypedKernelBound):
    """The HGAR plant for one configuration (``PlantConfig``) and one airframe."""

    _kernel_method = "step"

    def __init__(self, config: PlantConfig, airframe: Airframe = HGAR) -> None:
        self._airframe = airframe
        self._models: dict[float, PayloadModels] = {}
        self._config = config
        self.reconfigure(config)
        self._bind_typed()

    def _new_kernel(self) -> Any:
        """On the compiled path ``step`` is the typed kernel's (``hgar_fc.typed_kernel``)."""
        return None if _typed_kernel is None else _typed_kernel.PlantKernel(self, Plant.step)

    @property
    def config(self) -> PlantConfig:
        return self._config

    @property
    def airframe(self) -> Airframe:
        return self._airframe

    @property
    def arm_model(self) -> ArmModel:
        """The true arm constants (airframe values with the model-error scales applied)."""
        return self._arm

    @property
    def battery_model(self) -> BatteryModel:
        return self._battery

    def reconfigure(self, config: PlantConfig) -> None:
        """Apply new ``SIM_*`` values; they take effect at the next ``step``.

        A new SIM_PAYLOAD_KG changes the carried payload (and shifts the CG state) on the next
        step while the gripper is closed; the other values change the world from then on.
        """
        if config.drag_enabled != self._config.drag_enabled:
            self._models.clear()
        self._config = config
        af = self._airframe
        self._arm = ArmModel.from_mechanism(
            af.arm, config.arm_inertia_scale, config.arm_gravity_scale
        )
        self._battery = BatteryModel.build(af.battery, config.battery_capacity_ah)
        self._folded = (af.arm.beta_lock_rad,) * 4
        if self._typed is not None:
            self._typed.sync()

    def models(self, payload_kg: float) -> PayloadModels:
        """The cached per-payload models (built on first use)."""
        found = self._models.get(payload_kg)
        if found is not None:
            return found
        af = self._airframe
        mp = mass_properties(payload_kg)
        built = PayloadModels(
            mass_props=mp,
            body=body_dynamics(af, mp, self._config.drag_enabled),
            rotors=rotor_geometry(af, mp),
            ground=GroundModel.build(af.ground, mp, af.battery.wheel_drive_efficiency),
        )
        if len(self._models) >= _PAYLOAD_CACHE_SIZE:
            self._models.clear()
        self._models[payload_kg] = built
        return built

    # ------------------------------------------------------------------ initial state

    def initial_state(self, configuration: str = "ground", yaw_rad: float = 0.0) -> PlantState:
        """At rest on the wheels with the CG at the origin, heading ``yaw_rad``.

        "ground": arms folded and locked at beta_lock; "air": arms locked flat at 0.
        """
        arm_angle = {"ground": self._airframe.arm.beta_lock_rad, "air": 0.0}.get(configuration)
        if arm_angle is None:
            raise ValueError(
                f"unknown configuration {configuration!r}; choose one of {CONFIGURATIONS}"
            )
        if not math.isfinite(yaw_rad):
            raise ValueError(f"yaw_rad must be finite, got {yaw_rad!r}")
        cfg = self._config
        yaw = math.atan2(math.sin(yaw_rad), math.cos(yaw_rad))
        if yaw <= -math.pi:
            yaw = math.pi
        current, voltage = self._battery.current_a(
            cfg.battery_soc0, self._airframe.battery.avionics_power_w
        )
        beta = (arm_angle, arm_angle, arm_angle, arm_angle)
        return PlantState(
            t_s=0.0,
            pos_ned_m=(0.0, 0.0, 0.0),
            vel_ned_m_s=(0.0, 0.0, 0.0),
            quat_wxyz=level_quat(yaw),
            omega_frd_rad_s=(0.0, 0.0, 0.0),
            rotor_omega_rad_s=ZERO_QUAD,
            arm_angle_rad=beta,
            arm_rate_rad_s=ZERO_QUAD,
            arm_locked=(True, True, True, True),
            landed=True,
            hard_landing=False,
            touchdown_speed_m_s=0.0,
            ground_speed_m_s=0.0,
            ground_yaw_rate_rad_s=0.0,
            wheel_angle_rad=(0.0, 0.0),
            wheel_omega_rad_s=(0.0, 0.0),
            battery_soc=cfg.battery_soc0,
            consumed_ah=0.0,
            voltage_v=voltage,
            current_a=current,
            payload_kg=cfg.payload_kg,
            gripper_closed=True,
            specific_force_frd_m_s2=(0.0, 0.0, -self._airframe.gravity_m_s2),
        )

    # ------------------------------------------------------------------ step

    @staticmethod
    def _wrench(omega: Quad, omega_dot: Quad, beta: Quad, geom: RotorGeometry) -> Wrench:
        if beta == ZERO_QUAD:
            return level_wrench(omega, omega_dot, geom)
        cos, sin = math.cos, math.sin
        return rotor_wrench(
            omega,
            omega_dot,
            (cos(beta[0]), cos(beta[1]), cos(beta[2]), cos(beta[3])),
            (sin(beta[0]), sin(beta[1]), sin(beta[2]), sin(beta[3])),
            geom,
        )

    def _ground_step(
        self,
        state: PlantState,
        cmd: ActuatorCommand,
        pos: tuple[float, float, float],
        gm: GroundModel,
        wrench: Wrench,
        dt_s: float,
        wind: Vec3,
        k_fx: float,
    ) -> tuple[Body, Vec3, tuple[float, float, tuple[float, float], tuple[float, float]], float]:
        """One landed step (docs/model.md 7.2): (body, specific force, (v, r, wheel angles, wheel
        speeds), wheel power [W])."""
        g = self._airframe.gravity_m_s2
        if cmd.wheel_brake:
            body = (*pos, 0.0, 0.0, 0.0, *state.quat_wxyz, 0.0, 0.0, 0.0)
            return body, (0.0, 0.0, -g), (0.0, 0.0, state.wheel_angle_rad, (0.0, 0.0)), 0.0
        psi = yaw_of_level_quat(state.quat_wxyz)
        v, r = state.ground_speed_m_s, state.ground_yaw_rate_rad_s
        tau_l, tau_r = gm.applied_torques(cmd.wheel_torque_n_m, v, r)
        force, moment = gm.drive_force_moment(tau_l, tau_r)
        # rotor thrust along the rolling direction, and its yaw moment about P (not the CG)
        force += wrench[0]
        moment += wrench[5] + gm.cg_ahead_m * wrench[1] - gm.cg_right_m * wrench[0]
        if wind[0] or wind[1]:
            # the wind's push along the rolling direction; the ground model's own resistance
            # stands for the still-air part of the drag, and the tyres take the side force
            force += k_fx * (wind[0] * math.cos(psi) + wind[1] * math.sin(psi))
        xp, yp = gm.axle_from_cg(pos[0], pos[1], psi)
        wheel_angle = state.wheel_angle_rad
        xp, yp, psi, v1, r1, al, ar = gm.step(
            (xp, yp, psi, v, r, wheel_angle[0], wheel_angle[1]), force, moment, dt_s
        )
        cx, cy = gm.cg_from_axle(xp, yp, psi)
        vx, vy = gm.cg_velocity(v1, r1, psi)
        body = (cx, cy, 0.0, vx, vy, 0.0, *level_quat(psi), 0.0, 0.0, r1)
        # accelerometer: CG acceleration a_P + r' e_z x d e_x - r^2 d e_x, plus the ground's -g
        dv, dr = gm.accelerations(v1, r1, force, moment)
        d = gm.cg_ahead_m
        specific_force = (dv - r1 * r1 * d, v1 * r1 + dr * d, -g)
        power = gm.wheel_power_w(tau_l, tau_r, 0.5 * (v + v1), 0.5 * (r + r1))
        return body, specific_force, (v1, r1, (al, ar), gm.wheel_speeds(v1, r1)), power

    def step(
        self,
        state: PlantState,
        cmd: ActuatorCommand,
        dt_s: float = DEFAULT_DT_S,
        wind_ned_m_s: Vec3 = CALM,
    ) -> PlantState:
        """The state ``dt_s`` later with ``cmd`` held over the step (docs/model.md 4.5), in the air
        velocity ``wind_ned_m_s`` [m/s, NED] (held over the step)."""
        if not 0.0 < dt_s < math.inf:
            raise ValueError(f"dt_s must be a positive finite step, got {dt_s!r}")
        cfg = self._config
        g = self._airframe.gravity_m_s2

        # 1. payload
        payload = carried_payload_kg(cfg.payload_kg, cmd.gripper_closed)
        models = self._models.get(payload)
        if models is None:
            models = self.models(payload)
        pos = state.pos_ned_m
        if payload != state.payload_kg:
            old_cg = self.models(state.payload_kg).mass_props.cg_frd_m
            pos = shifted_cg_position(
                pos, state.quat_wxyz, old_cg, models.mass_props.cg_frd_m, state.landed
            )
        geom = models.rotors
        dyn = models.body

        # 2. rotors at the RK4 nodes
        target = clamp_commands(cmd.rotor_omega_rad_s, geom.omega_max_rad_s, cfg.motor_fail)
        cut = cfg.battery_fault is BatteryFault.CUT
        if cut:  # no power: the ESCs and the wheel drives stop (the rotors spin down by the lag)
            target = ZERO_QUAD
            cmd = dataclasses.replace(cmd, wheel_torque_n_m=(0.0, 0.0))
        lagged = cfg.motor_tau_s > 0.0
        if lagged:
            w0, wm, w1, d0, dm, d1 = lag_nodes(
                state.rotor_omega_rad_s, target, cfg.motor_tau_s, dt_s
            )
        else:
            w0 = wm = w1 = target
            d0 = dm = d1 = ZERO_QUAD
        kt = geom.k_t_n_s2

        # 3. arms: a common case first, every pin engaged and every arm seated on a stop
        beta0 = state.arm_angle_rad
        pins = cmd.arm_lock_engaged
        if pins == _ALL_TRUE and (beta0 == ZERO_QUAD or beta0 == self._folded):
            beta1 = betam = beta0
            rate1 = ZERO_QUAD
            locked = _ALL_TRUE
        else:
            thr0 = tuple(kt * w * w for w in w0)
            thrm = tuple(kt * w * w for w in wm)
            thr1 = tuple(kt * w * w for w in w1)
            arm = self._arm
            steps = [
                step_arm(arm, b, r, pin, (t0, tm, t1), dt_s)
                for b, r, pin, t0, tm, t1 in zip(
                    beta0, state.arm_rate_rad_s, pins, thr0, thrm, thr1, strict=True
                )
            ]
            jam = cfg.arm_jam
            if jam:
                # SIM_ARM_JAM: the arm's hinge is stuck where it is, whatever the thrust; an
                # engaged pin still locks it if it jammed on a stop.
                b = beta0[jam - 1]
                steps[jam - 1] = (b, 0.0, pins[jam - 1] and arm.seated(b), b)
            beta1 = (steps[0][0], steps[1][0], steps[2][0], steps[3][0])
            rate1 = (steps[0][1], steps[1][1], steps[2][1], steps[3][1])
            betam = (steps[0][3], steps[1][3], steps[2][3], steps[3][3])
            locked = (steps[0][2], steps[1][2], steps[2][2], steps[3][2])

        # 4. body: the rotor wrench at the RK4 nodes (once when nothing changes over the step)
        wr0 = self._wrench(w0, d0, beta0, geom)
        if not lagged and beta1 == beta0 and betam == beta0:
            wrm = wr1 = wr0
        else:
            wrm = self._wrench(wm, dm, betam, geom)
            wr1 = self._wrench(w1, d1, beta1, geom)

        landed = state.landed
        hard = state.hard_landing
        touchdown_speed = state.touchdown_speed_m_s
        wheel_angle = state.wheel_angle_rad
        wheel_power = 0.0
        ground_v = ground_r = 0.0
        wheel_omega = (0.0, 0.0)
        body = pos + state.vel_ned_m_s + state.quat_wxyz + state.omega_frd_rad_s
        if landed and lifts_off(-wr0[2], dyn.mass_kg, g):
            landed = False
            gm = models.ground
            psi = yaw_of_level_quat(state.quat_wxyz)
            r = state.ground_yaw_rate_rad_s
            vx, vy = gm.cg_velocity(state.ground_speed_m_s, r, psi)
            body = (*pos, vx, vy, 0.0, *state.quat_wxyz, 0.0, 0.0, r)
        if landed:
            body, specific_force, ground, wheel_power = self._ground_step(
                state, cmd, pos, models.ground, wrm, dt_s, wind_ned_m_s, dyn.drag_force_n_s_m[0]
            )
            ground_v, ground_r, wheel_angle, wheel_omega = ground
        else:
            body = dyn.rk4(body, wr0, wrm, wr1, dt_s, wind_ned_m_s)
            if touches_down(body):
                touchdown_speed = body[5]
                hard = hard or touchdown_speed > self._airframe.hard_landing_speed_m_s
                body = touchdown_body(body)
                landed = True
                specific_force = (0.0, 0.0, -g)
            else:
                specific_force = dyn.specific_force_frd(body, wr1, wind_ned_m_s)

        # 5. battery
        soc, consumed, voltage, current = self._battery.step(
            state.battery_soc,
            state.consumed_ah,
            self._battery.rotor_power_w(wm, kt) + wheel_power,
            dt_s,
        )
        if cut:  # the pack is disconnected: no current drawn, no voltage at the terminals
            soc, consumed, voltage, current = state.battery_soc, state.consumed_ah, 0.0, 0.0
        return PlantState(
            t_s=state.t_s + dt_s,
            pos_ned_m=body[0:3],
            vel_ned_m_s=body[3:6],
            quat_wxyz=body[6:10],
            omega_frd_rad_s=body[10:13],
            rotor_omega_rad_s=w1,
            arm_angle_rad=beta1,
            arm_rate_rad_s=rate1,
            arm_locked=locked,
            landed=landed,
            hard_landing=hard,
            touchdown_speed_m_s=touchdown_speed,
            ground_speed_m_s=ground_v,
            ground_yaw_rate_rad_s=ground_r,
            wheel_angle_rad=wheel_angle,
            wheel_omega_rad_s=wheel_omega,
            battery_soc=soc,
            consumed_ah=consumed,
            voltage_v=voltage,
            current_a=current,
            payload_kg=payload,
            gripper_closed=cmd.gripper_closed,
            specific_force_frd_m_s2=specific_force,
        )
