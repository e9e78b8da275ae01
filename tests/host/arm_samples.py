"""Joint values to test the kinematics at, shared by the solver, Robotics
Toolbox and URDF comparisons, and the Robotics Toolbox model they compare with."""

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


def rtb_robot(arm):
    """The arm in Peter Corke's Robotics Toolbox (RevoluteMDH / PrismaticMDH),
    with the arm file's base and tool frames: an independent modified DH."""
    import roboticstoolbox as rtb
    from spatialmath import SE3
    links = []
    for j in arm.joints:
        alpha, a = math.radians(j.dh.alpha), j.dh.a
        if j.type == "prismatic":
            links.append(rtb.PrismaticMDH(theta=math.radians(j.dh.theta), a=a, alpha=alpha, offset=j.dh.d))
        else:
            links.append(rtb.RevoluteMDH(d=j.dh.d, a=a, alpha=alpha, offset=math.radians(j.dh.theta)))
    return rtb.DHRobot(links, base=SE3(arm.base.matrix(), check=False),
                       tool=SE3(arm.tool_frame.matrix(), check=False), name=arm.name)
