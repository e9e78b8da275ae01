"""WiiArm host tools. The device and the native twin are the source of truth
for parameters and kinematics; this package talks to them, it never
re-implements them."""

# 0.2.0: the native core in-process (a compiled package); pip upgrades a 0.1
# install, which was pure Python, instead of keeping it.
__version__ = "0.2.0"
