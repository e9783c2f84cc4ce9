<?xml version="1.0"?>
<!-- Test-only 6-DOF arm (not the PA10): yaw, pitch, pitch, roll, pitch, roll; primitive geometry, est inertias. link6's frame is the flange. -->
<robot name="test_arm6">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="4.0"/>
      <inertia ixx="0.00973" ixy="0" ixz="0" iyy="0.00973" iyz="0" izz="0.01280"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.08" length="0.1"/></geometry></visual>
  </link>
  <link name="link1">
    <inertial><origin xyz="0 0 0.125"/><mass value="3.4"/>
      <inertia ixx="0.01983" ixy="0" ixz="0" iyy="0.01983" iyz="0" izz="0.00425"/></inertial>
    <visual><origin xyz="0 0 0.125"/><geometry><cylinder radius="0.05" length="0.25"/></geometry></visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" velocity="1.5" effort="100"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0 0 0.2"/><mass value="2.8"/>
      <inertia ixx="0.03908" ixy="0" ixz="0" iyy="0.03908" iyz="0" izz="0.00350"/></inertial>
    <visual><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.05" length="0.4"/></geometry></visual>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.25"/><axis xyz="0 1 0"/>
    <limit lower="-1.9199" upper="1.9199" velocity="1.5" effort="100"/>
  </joint>
  <link name="link3">
    <inertial><origin xyz="0 0 0.15"/><mass value="2.2"/>
      <inertia ixx="0.01788" ixy="0" ixz="0" iyy="0.01788" iyz="0" izz="0.00275"/></inertial>
    <visual><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.05" length="0.3"/></geometry></visual>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="-2.6180" upper="2.6180" velocity="2.0" effort="100"/>
  </joint>
  <link name="link4">
    <inertial><origin xyz="0 0 0.05"/><mass value="1.6"/>
      <inertia ixx="0.00182" ixy="0" ixz="0" iyy="0.00182" iyz="0" izz="0.00098"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.035" length="0.1"/></geometry></visual>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" velocity="3.0" effort="100"/>
  </joint>
  <link name="link5">
    <inertial><origin xyz="0 0 0.04"/><mass value="1.0"/>
      <inertia ixx="0.00084" ixy="0" ixz="0" iyy="0.00084" iyz="0" izz="0.00061"/></inertial>
    <visual><origin xyz="0 0 0.04"/><geometry><cylinder radius="0.035" length="0.08"/></geometry></visual>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-2.0944" upper="2.0944" velocity="3.0" effort="100"/>
  </joint>
  <link name="link6">
    <inertial><origin xyz="0 0 0.015"/><mass value="0.40000000000000036"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="0.00025"/></inertial>
    <visual><origin xyz="0 0 0.015"/><geometry><cylinder radius="0.035" length="0.03"/></geometry></visual>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0.08"/><axis xyz="0 0 1"/>
    <limit lower="-6.1087" upper="6.1087" velocity="3.0" effort="100"/>
  </joint>
  <!-- One actuator per joint (effort limits from the joints' <limit effort>), so the
       arm can be simulated with a driver; as a controller model nothing changes. -->
  <transmission name="joint1_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint1_motor"/></transmission>
  <transmission name="joint2_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint2_motor"/></transmission>
  <transmission name="joint3_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint3"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint3_motor"/></transmission>
  <transmission name="joint4_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint4"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint4_motor"/></transmission>
  <transmission name="joint5_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint5"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint5_motor"/></transmission>
  <transmission name="joint6_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint6"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint6_motor"/></transmission>
</robot>
