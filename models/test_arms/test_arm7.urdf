<?xml version="1.0"?>
<!-- Test-only 7-DOF arm (not the PA10): alternating yaw/pitch axes; primitive geometry, est inertias. link7's frame is the flange. -->
<robot name="test_arm7">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="4.0"/>
      <inertia ixx="0.00973" ixy="0" ixz="0" iyy="0.00973" iyz="0" izz="0.01280"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.08" length="0.1"/></geometry></visual>
  </link>
  <link name="link1">
    <inertial><origin xyz="0 0 0.12"/><mass value="3.4"/>
      <inertia ixx="0.01844" ixy="0" ixz="0" iyy="0.01844" iyz="0" izz="0.00425"/></inertial>
    <visual><origin xyz="0 0 0.12"/><geometry><cylinder radius="0.05" length="0.24"/></geometry></visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-2.8798" upper="2.8798" velocity="1.5" effort="100"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0 0 0.1"/><mass value="2.8"/>
      <inertia ixx="0.01108" ixy="0" ixz="0" iyy="0.01108" iyz="0" izz="0.00350"/></inertial>
    <visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.2"/></geometry></visual>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.24"/><axis xyz="0 1 0"/>
    <limit lower="-2.0071" upper="2.0071" velocity="1.5" effort="100"/>
  </joint>
  <link name="link3">
    <inertial><origin xyz="0 0 0.1"/><mass value="2.2"/>
      <inertia ixx="0.00871" ixy="0" ixz="0" iyy="0.00871" iyz="0" izz="0.00275"/></inertial>
    <visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.2"/></geometry></visual>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-2.8798" upper="2.8798" velocity="1.7" effort="100"/>
  </joint>
  <link name="link4">
    <inertial><origin xyz="0 0 0.1"/><mass value="1.6"/>
      <inertia ixx="0.00582" ixy="0" ixz="0" iyy="0.00582" iyz="0" izz="0.00098"/></inertial>
    <visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.035" length="0.2"/></geometry></visual>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
    <limit lower="-2.0071" upper="2.0071" velocity="2.0" effort="100"/>
  </joint>
  <link name="link5">
    <inertial><origin xyz="0 0 0.1"/><mass value="1.0"/>
      <inertia ixx="0.00364" ixy="0" ixz="0" iyy="0.00364" iyz="0" izz="0.00061"/></inertial>
    <visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.035" length="0.2"/></geometry></visual>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-2.8798" upper="2.8798" velocity="2.5" effort="100"/>
  </joint>
  <link name="link6">
    <inertial><origin xyz="0 0 0.04"/><mass value="0.40000000000000036"/>
      <inertia ixx="0.00034" ixy="0" ixz="0" iyy="0.00034" iyz="0" izz="0.00025"/></inertial>
    <visual><origin xyz="0 0 0.04"/><geometry><cylinder radius="0.035" length="0.08"/></geometry></visual>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
    <limit lower="-2.0071" upper="2.0071" velocity="3.0" effort="100"/>
  </joint>
  <link name="link7">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.3"/>
      <inertia ixx="0.00013" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.00018"/></inertial>
    <visual><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.035" length="0.04"/></geometry></visual>
  </link>
  <joint name="joint7" type="revolute">
    <parent link="link6"/><child link="link7"/>
    <origin xyz="0 0 0.08"/><axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" velocity="3.0" effort="100"/>
  </joint>
  <!-- One actuator per joint (effort limits from the joints' <limit effort>), so the
       arm can be simulated with a driver; as a controller model nothing changes. -->
  <transmission name="joint1_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint1_motor"/></transmission>
  <transmission name="joint2_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint2_motor"/></transmission>
  <transmission name="joint3_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint3"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint3_motor"/></transmission>
  <transmission name="joint4_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint4"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint4_motor"/></transmission>
  <transmission name="joint5_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint5"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint5_motor"/></transmission>
  <transmission name="joint6_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint6"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint6_motor"/></transmission>
  <transmission name="joint7_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="joint7"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="joint7_motor"/></transmission>
</robot>
