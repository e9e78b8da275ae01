"""Joint values to test the kinematics at, shared by the solver, Robotics
Toolbox and URDF comparisons."""

import math


def random_q(arm, rng):
    """A uniform sample of the arm's joint space (C++ units: rad, m), as
    Python floats: within the limits of a limited joint (JointSpec.si
    converts the arm file's degrees), a turn for an unlimited revolute one,
    0..1.5 m for an unlimited prismatic one."""
    q = []
    for j in arm.joints:
        if j.limited:
            lo, hi = j.si(j.min), j.si(j.max)
        else:
            lo, hi = (0.0, 1.5) if j.type == "prismatic" else (-math.pi, math.pi)
        q.append(float(rng.uniform(lo, hi)))
    return q
