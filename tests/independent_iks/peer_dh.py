"""Peer IK libraries built straight from the robot dict's D-H table (no ikcheck code).

For the wrappers ``ur_eaik.py`` and ``g6r_ssik.py``: EAIK's ``DhRobot`` and ssik's
``Manipulator.from_dh`` both take the standard D-H alpha, a, d of the file, with the
joint variable the z rotation from the table's zero. A robot dict's ``theta`` offsets
are taken off the joint values (q = theta - offset) and its base and tool off the pose
(``ur_classic.flange_pose``). The models are kept per table in a module global (the
worker calls the target once per pose with a fresh dict of the same robot).
"""
import json

import numpy as np

from ur_classic import flange_pose

_MODELS = {}


def dh_arrays(robot):
    """alpha, a, d, theta (6,) each, SI, of a standard D-H 6R robot dict; refuses others."""
    J = robot["joints"]
    if robot.get("convention", "dh") != "dh" or any(j["type"] != "revolute" for j in J):
        raise ValueError("standard D-H, revolute joints only")
    return tuple(np.array([float(j[k]) for j in J]) for k in ("alpha", "a", "d", "theta"))


def model(name, robot, build):
    """The peer model ``build(alpha, a, d)`` of this robot's table, built once."""
    al, a, d, th = dh_arrays(robot)
    # rounded: the table read here and the robot dict may differ in a last bit
    key = (name, json.dumps(np.round(np.concatenate([al, a, d]), 12).tolist()))
    if key not in _MODELS:
        _MODELS[key] = build(al, a, d)
    return _MODELS[key], th


def flange(T, robot):
    """The pose of frame 6 in frame 0: base^-1 T tool^-1 (4, 4)."""
    return flange_pose(T, robot)
