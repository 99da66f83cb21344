<?xml version="1.0"?>
<!-- Kinova Gen3 lite, the arm's six joints only (no meshes, no gripper), written from the
     joint origins, axes and limits of kortex_description/arms/gen3_lite/6dof/urdf/
     gen3_lite_macro.xacro in Kinovarobotics/ros_kortex (commit 6cd75d45f4d0).
     The vendor writes pi as 3.1416 and pi/2 as 1.5708, as kept here: axes 2 and 3 are
     then 7.3e-6 rad from parallel, and ikcheck refuses the file saying so
     (tests/test_urdf.py). -->
<robot name="kinova_gen3_lite">
  <link name="base_link"/>
  <link name="shoulder_link"/>
  <link name="arm_link"/>
  <link name="forearm_link"/>
  <link name="lower_wrist_link"/>
  <link name="upper_wrist_link"/>
  <link name="end_effector_link"/>
  <link name="tool_frame"/>
  <joint name="joint_1" type="revolute">
    <origin xyz="0 0 0.12825" rpy="0 0 0"/>
    <parent link="base_link"/><child link="shoulder_link"/>
    <axis xyz="0 0 1"/><limit lower="-2.68" upper="2.68" effort="10" velocity="1.6"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <origin xyz="0 -0.03 0.115" rpy="1.5708 0 0"/>
    <parent link="shoulder_link"/><child link="arm_link"/>
    <axis xyz="0 0 1"/><limit lower="-2.61" upper="2.61" effort="14" velocity="1.6"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <origin xyz="0 0.28 0" rpy="-3.1416 0 0"/>
    <parent link="arm_link"/><child link="forearm_link"/>
    <axis xyz="0 0 1"/><limit lower="-2.61" upper="2.61" effort="10" velocity="1.6"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <origin xyz="0 -0.14 0.02" rpy="1.5708 0 0"/>
    <parent link="forearm_link"/><child link="lower_wrist_link"/>
    <axis xyz="0 0 1"/><limit lower="-2.6" upper="2.6" effort="7" velocity="1.6"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <origin xyz="0.0285 0 0.105" rpy="0 1.5708 0"/>
    <parent link="lower_wrist_link"/><child link="upper_wrist_link"/>
    <axis xyz="0 0 1"/><limit lower="-2.53" upper="2.53" effort="7" velocity="1.6"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <origin xyz="-0.105 0 0.0285" rpy="0 -1.5708 0"/>
    <parent link="upper_wrist_link"/><child link="end_effector_link"/>
    <axis xyz="0 0 1"/><limit lower="-2.6" upper="2.6" effort="7" velocity="3.2"/>
  </joint>
  <joint name="tool_frame_joint" type="fixed">
    <origin xyz="0 0 0.130" rpy="0 0 1.57079632679"/>
    <parent link="end_effector_link"/><child link="tool_frame"/>
  </joint>
</robot>
