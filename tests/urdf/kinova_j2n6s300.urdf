<?xml version="1.0"?>
<!-- Kinova Jaco 2 (j2n6s300: 6 joints, non-spherical 60-degree wrist), the arm's joints
     only (no meshes, no fingers), written from the joint origins, axes and limits of
     kinova_description/urdf/j2n6s300.xacro in Kinovarobotics/kinova-ros
     (commit 924781d3dfe2). A general 6R whose elimination degenerates (parallel axes
     2 and 3): the poses near a fold where the solver lost two solutions are in
     tests/test_general6r.py. -->
<robot name="j2n6s300">
  <link name="root"/><link name="link_1"/><link name="link_2"/><link name="link_3"/>
  <link name="link_4"/><link name="link_5"/><link name="link_6"/><link name="end_effector"/>
  <joint name="joint_1" type="continuous">
    <origin xyz="0 0 0.15675" rpy="0 3.141592653589793 0"/>
    <parent link="root"/><child link="link_1"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <origin xyz="0 0.0016 -0.11875" rpy="-1.5707963267948966 0 3.141592653589793"/>
    <parent link="link_1"/><child link="link_2"/><axis xyz="0 0 1"/>
    <limit lower="0.8203047484373349" upper="5.462880558742252" effort="40" velocity="0.63"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <origin xyz="0 -0.410 0" rpy="0 3.141592653589793 0"/>
    <parent link="link_2"/><child link="link_3"/><axis xyz="0 0 1"/>
    <limit lower="0.33161255787892263" upper="5.951572749300664" effort="40" velocity="0.63"/>
  </joint>
  <joint name="joint_4" type="continuous">
    <origin xyz="0 0.2073 -0.0114" rpy="-1.5707963267948966 0 3.141592653589793"/>
    <parent link="link_3"/><child link="link_4"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="joint_5" type="continuous">
    <origin xyz="0 -0.03703 -0.06414" rpy="1.0471975511965976 0 3.141592653589793"/>
    <parent link="link_4"/><child link="link_5"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="joint_6" type="continuous">
    <origin xyz="0 -0.03703 -0.06414" rpy="1.0471975511965976 0 3.141592653589793"/>
    <parent link="link_5"/><child link="link_6"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="joint_end_effector" type="fixed">
    <origin xyz="0 0 -0.1600" rpy="3.141592653589793 0 1.5707963267948966"/>
    <parent link="link_6"/><child link="end_effector"/>
  </joint>
</robot>
