"""The nominal layout of the bench: what the experimenter set up and a participant remembers.

World frame (m): z up; the participant stands at −y facing +y; the table top is at
``TABLE_TOP_Z``; the force plate's top at ``PLATE_TOP_Z``; the start bin at −x and the end bin
at +x, their centres ``BIN_SEPARATION_M`` apart. Bin sizes are outer dimensions (3 mm walls and
floor). These numbers mirror ``assets/scene.xml`` (a test compiles the scene and checks them).

Hand poses: the hand frame has x distal (towards the fingertips), z along the finger hinges,
y from the thumb towards the fingers. In the task pose ``HAND_QUAT`` the fingers point away from
the participant (+y world), the hinge axes are vertical and the thumb is on the +x side: the hand
grasps the standing cylinder from the side, above the bin rim (7.6 cm start bin, 12 cm object:
4.4 cm of it stand out).

The participants may use only this nominal layout (a person's memory of the set-up), never the
live object state; :class:`Geometry` is what :attr:`myotact.bench.Bench.geometry` returns.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from myotact.bench.handgen import HandShape, strip_axis, tip_positions

__all__ = [
    "TABLE_TOP_Z", "PLATE_TOP_Z", "BIN_SEPARATION_M", "START_BIN_CENTRE", "END_BIN_CENTRE",
    "START_BIN_SIZE", "END_BIN_SIZE", "BIN_WALL_M", "OBJECT_LENGTH_M", "OBJECT_DIAMETER_M",
    "HAND_QUAT", "GRASP_POINT_HAND", "GRASP_HEIGHT_ABOVE_BASE_M", "Geometry", "nominal_geometry",
    "tilt_deg",
]

TABLE_TOP_Z = 0.75
#: top surface of the force plate (load cells 2 cm, plate 1 cm)
PLATE_TOP_Z = 0.78
BIN_SEPARATION_M = 0.175
#: bottom centre of each bin (on the plate top)
START_BIN_CENTRE = (-0.0875, 0.0, PLATE_TOP_Z)
END_BIN_CENTRE = (0.0875, 0.0, PLATE_TOP_Z)
#: outer x, y, height
START_BIN_SIZE = (0.038, 0.038, 0.076)
END_BIN_SIZE = (0.038, 0.038, 0.051)
BIN_WALL_M = 0.003
OBJECT_LENGTH_M = 0.12
OBJECT_DIAMETER_M = 0.02
#: hand orientation of the task (w, x, y, z): rotation of +90° about world z
HAND_QUAT = (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))
#: where the object's axis lies, in the hand frame, in a good grasp (thumb pad against the
#: middle of the fingers' palmar surface), m
GRASP_POINT_HAND = (0.154, -0.002)
#: height of the hand's mid-plane above the object's base in a good grasp (the fingers, 3.2 cm
#: wide, clear the start bin's rim by 7 mm and stay 8 mm below the object's top)
GRASP_HEIGHT_ABOVE_BASE_M = 0.096


def _rot_z90(v):
    """Hand-frame vector → world, for HAND_QUAT."""
    return np.array([-v[1], v[0], v[2]])


@dataclass(frozen=True)
class Geometry:
    """Nominal layout and good hand poses (all world frame, m; quaternions w, x, y, z)."""

    table_top_z: float
    plate_top_z: float
    start_bin_centre: np.ndarray      # bottom centre (on the plate)
    start_bin_size: np.ndarray        # outer x, y, height
    end_bin_centre: np.ndarray
    end_bin_size: np.ndarray
    bin_wall_m: float
    bin_separation_m: float
    object_length_m: float
    object_diameter_m: float
    object_start_pos: np.ndarray      # centre of the object standing in the start bin
    object_place_pos: np.ndarray      # centre of the object standing in the end bin
    hand_quat: np.ndarray             # task orientation of the hand
    grasp_pos: np.ndarray             # wrist of a good grasp of the object in the start bin
    pregrasp_pos: np.ndarray          # wrist before the approach: 6 cm back from grasp_pos
    place_pos: np.ndarray             # wrist that stands the held object in the end bin
    home_pos: np.ndarray              # wrist at reset: 12 cm back from grasp_pos, 10 cm up
    rezero_pos: np.ndarray            # behind the force plate (the paper's re-zero position)
    approach_dir: np.ndarray          # horizontal unit vector of the approach (hand x)
    finger_dir: np.ndarray            # horizontal unit vector from the thumb towards the fingers
    finger_length_m: float            # strip length along the finger (base to tip)
    open_aperture_m: float            # fingertip-to-thumb-tip distance of the open hand
    closing_speed_m_s: float          # fingertip speed at full command
    object_mass_kg: float             # the cylinder's mass ([bench] object_mass_kg)

    def wrist_for_object(self, object_centre) -> np.ndarray:
        """Wrist position (hand in ``hand_quat``) that grasps an upright object whose centre is
        at ``object_centre`` at the good spot."""
        c = np.asarray(object_centre, float)
        base_z = c[2] - self.object_length_m / 2
        g = _rot_z90((GRASP_POINT_HAND[0], GRASP_POINT_HAND[1], 0.0))
        return np.array([c[0] - g[0], c[1] - g[1], base_z + GRASP_HEIGHT_ABOVE_BASE_M])


def nominal_geometry(*, closing_speed_m_s: float = 0.30,
                     object_mass_kg: float | None = None) -> Geometry:
    """The layout from the constants of this module and the hand's shape (no model needed);
    ``object_mass_kg`` defaults to the config's ``[bench] object_mass_kg``."""
    if object_mass_kg is None:
        from myotact.config import BenchConfig
        object_mass_kg = BenchConfig().object_mass_kg
    shape = HandShape()
    finger_length_m = strip_axis(shape)[2]
    ft, tt = tip_positions(shape, 0.0)
    open_aperture_m = math.hypot(ft[0] - tt[0], ft[1] - tt[1])
    floor = BIN_WALL_M
    start = np.array(START_BIN_CENTRE)
    end = np.array(END_BIN_CENTRE)
    obj_start = start + [0, 0, floor + OBJECT_LENGTH_M / 2]
    obj_place = end + [0, 0, floor + OBJECT_LENGTH_M / 2]
    approach = _rot_z90((1.0, 0.0, 0.0))
    finger = _rot_z90((0.0, 1.0, 0.0))
    g = Geometry(
        table_top_z=TABLE_TOP_Z, plate_top_z=PLATE_TOP_Z,
        start_bin_centre=start, start_bin_size=np.array(START_BIN_SIZE),
        end_bin_centre=end, end_bin_size=np.array(END_BIN_SIZE), bin_wall_m=BIN_WALL_M,
        bin_separation_m=BIN_SEPARATION_M, object_length_m=OBJECT_LENGTH_M,
        object_diameter_m=OBJECT_DIAMETER_M, object_start_pos=obj_start,
        object_place_pos=obj_place, hand_quat=np.array(HAND_QUAT),
        grasp_pos=np.zeros(3), pregrasp_pos=np.zeros(3), place_pos=np.zeros(3),
        home_pos=np.zeros(3), rezero_pos=np.zeros(3), approach_dir=approach, finger_dir=finger,
        finger_length_m=finger_length_m, open_aperture_m=open_aperture_m,
        closing_speed_m_s=closing_speed_m_s, object_mass_kg=object_mass_kg,
    )
    grasp = g.wrist_for_object(obj_start)
    # placing: the same grip, with the object standing on the end bin's floor
    place = g.wrist_for_object(obj_place)
    object.__setattr__(g, "grasp_pos", grasp)
    object.__setattr__(g, "pregrasp_pos", grasp - 0.06 * approach)
    object.__setattr__(g, "place_pos", place)
    object.__setattr__(g, "home_pos", grasp - 0.12 * approach + [0, 0, 0.10])
    object.__setattr__(g, "rezero_pos", np.array([0.0, 0.20, PLATE_TOP_Z + 0.15]))
    for f in ("start_bin_centre", "start_bin_size", "end_bin_centre", "end_bin_size",
              "object_start_pos", "object_place_pos", "hand_quat", "grasp_pos", "pregrasp_pos",
              "place_pos", "home_pos", "rezero_pos", "approach_dir", "finger_dir"):
        getattr(g, f).setflags(write=False)
    return g


def tilt_deg(quat) -> float:
    """Angle between the object's axis and the vertical, degrees, for quaternion (w, x, y, z)."""
    w, x, y, z = quat
    n = w * w + x * x + y * y + z * z
    cz = 1.0 - 2.0 * (x * x + y * y) / n
    return math.degrees(math.acos(max(-1.0, min(1.0, cz))))
