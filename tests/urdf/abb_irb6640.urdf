<?xml version="1.0"?>
<!-- ABB IRB 6640-185/2.80: joint origins, axes and limits of
     abb_irb6640_support/urdf/irb6640_185_280_macro.xacro in ros-industrial/abb
     (commit 77db19bdb098), no meshes. Its balancer's cylinder and piston hang from
     links 1 and 2 on mimic joints: leaves that cannot be the tip, so the file needs no
     tip (tests/test_urdf.py). -->
<robot name="abb_irb6640_185_280">
  <link name="base_link"/><link name="base"/>
  <link name="link_1"/><link name="link_2"/><link name="link_3"/>
  <link name="link_4"/><link name="link_5"/><link name="link_6"/><link name="tool0"/>
  <link name="link_cylinder"/><link name="link_piston"/>
  <joint name="joint_1" type="revolute">
    <origin xyz="0 0 0.780" rpy="0 0 0"/><parent link="base_link"/><child link="link_1"/>
    <axis xyz="0 0 1"/><limit lower="-2.967" upper="2.967" effort="0" velocity="1.7453"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <origin xyz="0.320 0 0" rpy="0 0 0"/><parent link="link_1"/><child link="link_2"/>
    <axis xyz="0 1 0"/><limit lower="-1.134" upper="1.4855" effort="0" velocity="1.5707"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <origin xyz="0 0 1.075" rpy="0 0 0"/><parent link="link_2"/><child link="link_3"/>
    <axis xyz="0 1 0"/><limit lower="-3.142" upper="1.222" effort="0" velocity="1.5707"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <origin xyz="0 0 0.2" rpy="0 0 0"/><parent link="link_3"/><child link="link_4"/>
    <axis xyz="1 0 0"/><limit lower="-5.236" upper="5.236" effort="0" velocity="2.9671"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <origin xyz="1.392 0 0" rpy="0 0 0"/><parent link="link_4"/><child link="link_5"/>
    <axis xyz="0 1 0"/><limit lower="-2.094" upper="2.094" effort="0" velocity="2.4435"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <origin xyz="0.2 0 0" rpy="0 0 0"/><parent link="link_5"/><child link="link_6"/>
    <axis xyz="1 0 0"/><limit lower="-6.283" upper="6.283" effort="0" velocity="3.3161"/>
  </joint>
  <joint name="joint_6-tool0" type="fixed">
    <origin xyz="0 0 0" rpy="0 1.57079632679 0"/><parent link="link_6"/><child link="tool0"/>
  </joint>
  <joint name="base_link-base" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/><parent link="base_link"/><child link="base"/>
  </joint>
  <joint name="joint_cylinder" type="continuous">
    <origin xyz="-0.3647 0 -0.1455" rpy="0 0 0"/><parent link="link_1"/><child link="link_cylinder"/>
    <axis xyz="0 1 0"/><mimic joint="joint_2" multiplier="-0.25"/>
  </joint>
  <joint name="joint_piston" type="continuous">
    <origin xyz="-0.22 0 -0.0672" rpy="0 0 0"/><parent link="link_2"/><child link="link_piston"/>
    <axis xyz="0 1 0"/><mimic joint="joint_2" multiplier="-1.25"/>
  </joint>
</robot>
