"""Flight and ground control laws of the firmware (docs/model.md 5.2-5.4, 7.3).

Role: pure functions and tiny stateful filters on plain floats and tuples, called from the 500 Hz
fast loop: ``altitude`` (thrust, 5.2), ``position`` (outer loop and tilt mapping, 5.3),
``attitude`` (exact feedback linearisation, 5.4) and ``ground`` (wheel torques, 7.3).
"""
