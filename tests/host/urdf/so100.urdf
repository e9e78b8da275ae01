<?xml version="1.0"?>
<!-- Joint facts (origins, axes, limits) of TheRobotStudio/SO-ARM100 Simulation/SO100/so100.urdf
     at commit fda892cba81032c46c40976a48c9ceadbf40a9ca (Apache-2.0), links emptied: no meshes, inertia or
     transmissions. A test fixture: tests/host/test_urdf_import.py imports it. -->
<robot name="so_arm100">
  <link name="base">
    </link>
  <link name="shoulder">
    </link>
  <link name="upper_arm">
    </link>
  <link name="lower_arm">
    </link>
  <link name="wrist">
    </link>
  <link name="gripper">
    </link>
  <link name="jaw">
    </link>
  <joint name="shoulder_pan" type="revolute">
    <parent link="base" />
    <child link="shoulder" />
    <origin xyz="0 -0.0452 0.0165" rpy="1.57079 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-2" upper="2" effort="35" velocity="1" />
  </joint>
  <joint name="shoulder_lift" type="revolute">
    <parent link="shoulder" />
    <child link="upper_arm" />
    <origin xyz="0 0.1025 0.0306" rpy="-1.8 0 0" />
    <axis xyz="1 0 0" />
    <limit lower="0" upper="3.5" effort="35" velocity="1" />
  </joint>
  <joint name="elbow_flex" type="revolute">
    <parent link="upper_arm" />
    <child link="lower_arm" />
    <origin xyz="0 0.11257 0.028" rpy="1.57079 0 0" />
    <axis xyz="1 0 0" />
    <limit lower="-3.14158" upper="0" effort="35" velocity="1" />
  </joint>
  <joint name="wrist_flex" type="revolute">
    <parent link="lower_arm" />
    <child link="wrist" />
    <origin xyz="0 0.0052 0.1349" rpy="-1 0 0" />
    <axis xyz="1 0 0" />
    <limit lower="-2.5" upper="1.2" effort="35" velocity="1" />
  </joint>
  <joint name="wrist_roll" type="revolute">
    <parent link="wrist" />
    <child link="gripper" />
    <origin xyz="0 -0.0601 0" rpy="0 1.57079 0" />
    <axis xyz="0 1 0" />
    <limit lower="-3.14158" upper="3.14158" effort="35" velocity="1" />
  </joint>
  <joint name="gripper" type="revolute">
    <parent link="gripper" />
    <child link="jaw" />
    <origin xyz="-0.0202 -0.0244 0" rpy="0 3.14158 0" />
    <axis xyz="0 0 1" />
    <limit lower="-0.2" upper="2.0" effort="35" velocity="1" />
  </joint>
</robot>
