"""Minimal ground contact of the flight model: lift-off and touchdown (docs/model.md 4.4).

Role: decides when the plant switches between the ground model (landed, ``wheels.py``) and the
flight model (``rigid_body.py``). While LANDED the body is held at z = 0, level, with no vertical
motion. Lift-off happens when the total vertical thrust exceeds m g (strictly). Touchdown happens
when z >= 0 with vz > 0 (NED, moving down): z is set to 0, velocities and rates to zero, the
attitude is levelled keeping the heading, and a landing faster than the airframe's hard-landing
speed (1 m/s) latches the hard-landing flag.
"""

from __future__ import annotations

import math

from hgar_fc.frames import level_quat
from hgar_fc.sim.rigid_body import Body


def lifts_off(vertical_thrust_n: float, mass_kg: float, gravity_m_s2: float) -> bool:
    """True when the rotors carry more than the weight (docs/model.md 4.4: T cos(phi) cos(theta) >
    m g,
    level while landed)."""
    return vertical_thrust_n > mass_kg * gravity_m_s2


def touches_down(body: Body) -> bool:
    """True when the flying body has reached the ground moving down: z >= 0 and vz > 0."""
    return body[2] >= 0.0 and body[5] > 0.0


def touchdown_body(body: Body) -> Body:
    """The body after touchdown: on the ground, at rest, level, heading kept."""
    yaw = math.atan2(
        2.0 * (body[6] * body[9] + body[7] * body[8]),
        1.0 - 2.0 * (body[8] * body[8] + body[9] * body[9]),
    )
    return (body[0], body[1], 0.0, 0.0, 0.0, 0.0, *level_quat(yaw), 0.0, 0.0, 0.0)
