"""Physical facts of the K-Team Khepera III that the driver and the simulator share (no ROS).

Sources: the Khepera III user manual (v2.2 appendix A, v3.x), K-Team's ``kh3server.c``, the EPFL
Khepera III Toolbox and the Webots ``Khepera3.proto`` model. Where they disagree the value is a
parameter of the node that uses it, with the default below.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

#: Names of the 11 IR sensors in the order of the ``N`` (and ``O``) reply.
IR_NAMES: tuple[str, ...] = (
    "back_left", "left_90", "left_45", "front_left", "front_right", "right_45", "right_90",
    "back_right", "back", "ground_right", "ground_left",
)  # fmt: skip
N_IR = len(IR_NAMES)
#: Indices of the 9 ring sensors (the two last ones look at the ground).
RING = tuple(range(9))
GROUND = (9, 10)


class SensorPose(NamedTuple):
    """Where a sensor sits on the body: x forward, y left (m), heading (rad, CCW from x)."""

    x: float
    y: float
    heading: float


#: Poses of the 11 IR sensors (Webots model, mirrored where it is not symmetric); the ground
#: sensors look down, their heading is that of the body.
IR_POSES: tuple[SensorPose, ...] = tuple(
    SensorPose(x / 1000.0, y / 1000.0, math.radians(h))
    for x, y, h in (
        (-40.4, 49.6, 129.2), (14.8, 63.0, 76.7), (48.8, 45.4, 42.8), (65.6, 15.5, 13.3),
        (65.6, -15.5, -13.3), (48.8, -45.4, -42.8), (14.8, -63.0, -76.7),
        (-40.4, -49.6, -129.2), (-55.0, 0.0, 180.0), (60.0, -9.9, 0.0), (60.0, 9.9, 0.0),
    )
)  # fmt: skip

#: Ring IR response to a white obstacle: distance (m), reading, noise sd as a fraction of the
#: reading. Interpolate linearly; beyond the last distance the reading stays at the last value.
IR_RESPONSE = np.array(
    [
        (0.0, 3983, 0.0015), (0.0045, 3967, 0.0010), (0.0090, 3947, 0.0024),
        (0.0135, 3561, 0.0955), (0.0180, 2645, 0.1913), (0.0225, 1945, 0.2228),
        (0.0270, 1426, 0.2336), (0.0315, 1093, 0.2315), (0.0360, 841, 0.2403),
        (0.0405, 653, 0.2669), (0.0495, 420, 0.2315), (0.0585, 284, 0.2059),
        (0.0675, 193, 0.1462), (0.0765, 138, 0.1477), (0.0855, 101, 0.1195),
        (0.0945, 78, 0.1478), (0.1035, 60, 0.2162), (0.1530, 23, 0.5235),
        (0.2520, 11, 0.8371), (0.3510, 10, 0.9243), (0.4455, 7, 1.0),
    ]
)  # fmt: skip
IR_MAX_READING = 4095  # readings are 0..4095 (the manual says 10 bit; about 4000 is seen)
IR_USEFUL_RANGE = 0.15  # m: beyond about 10-15 cm the reading is noise
IR_FIELD_OF_VIEW = math.radians(30.0)  # full cone of a ring sensor (three rays at -15, 0, +15)


def ir_reading(distance: float) -> float:
    """Mean ring IR reading for a white obstacle ``distance`` m away (the response table)."""
    return float(np.interp(distance, IR_RESPONSE[:, 0], IR_RESPONSE[:, 1]))


def ir_noise_sd(distance: float) -> float:
    """Noise sd (reading units) at ``distance``: fraction x mean reading (the response table)."""
    return float(np.interp(distance, IR_RESPONSE[:, 0], IR_RESPONSE[:, 2])) * ir_reading(distance)


def ir_distance(reading: float) -> float:
    """Distance (m) whose mean reading is ``reading``, inverting the response table; ``inf``
    when the reading is at or below what an obstacle at the useful range gives."""
    readings = IR_RESPONSE[:, 1][::-1]  # increasing
    distances = IR_RESPONSE[:, 0][::-1]
    if reading <= ir_reading(IR_USEFUL_RANGE):
        return math.inf
    return float(np.interp(reading, readings, distances))


# --- body and motion ---------------------------------------------------------------------------
BODY_DIAMETER = 0.130  # m
WHEEL_DIAMETER = 0.041  # m
WHEEL_RADIUS = WHEEL_DIAMETER / 2.0
WHEEL_BASE = 0.08841  # m between the wheels (calibrated; other models use 0.0885-0.0916)
ENCODER_COUNTS_PER_TURN = 2764  # older firmware: 0.047 mm per pulse

#: Firmware speed units per mm/s: before firmware 3.0, and from 3.0 on.
SPEED_UNITS_PER_MM_S_OLD = 144.01
SPEED_UNITS_PER_MM_S_V3 = 218.72
SPEED_MAX_UNITS = 48000  # open-loop maximum (333 mm/s with the old factor)
SPEED_MAX_REGULATED_UNITS = 43000


def speed_factor_for_firmware(version: int) -> float:
    """Firmware speed units per m/s for a firmware major ``version`` (the ``B`` reply)."""
    per_mm = SPEED_UNITS_PER_MM_S_V3 if version >= 3 else SPEED_UNITS_PER_MM_S_OLD
    return per_mm * 1000.0
