<?xml version="1.0"?>
<!--
  Mitsubishi PA10-6C with an ATI mini45 F/T sensor and a tool handle, for vfdrake.

  Written from /work/shared/reference/pa10-and-mini45-parameters.md (no public URDF of the
  6C exists). Link lengths 317 / 450 / 480 / 70 mm (libmove3d pa10Const.h, TAMS flange
  adapter, HuMAnS KinematicData). Every value marked (est) is an estimate, not datasheet.

  Axis convention (ours; public models disagree on signs): all joint axes positive, at zero
  the arm points straight up along +z of the base. S1 yaw about +z, S2 pitch about +y,
  E1 pitch about +y, E2 forearm roll about +z, W1 pitch about +y, W2 roll about +z.
  Each link frame sits at its joint; link6's frame is E, at the flange face, z out of the
  flange, 1.317 m above the base at zero.

  Sensor: link `mini45` welded to the flange face; link `tool_handle` welded to the mini45's
  tool-side face (15.7 mm out). The tool_handle frame is the sensor measuring frame S.

  Position limits: ARTE PA-10 parameters.m (6-DOF). Velocity limits: OpenRAVE maxvel of the
  matching 7C joints (est mapping). Effort caps: 7C software command caps (est mapping).
  Masses: Mitsubishi 7-axis data (OpenRAVE / OpenHRP / MBDyn); upper arm = 7C links 2+3
  (est). Inertias: cylinder approximations, +-50 % (est).
  Rotors: motor-side inertia 3.0e-4 (S1, S2), 8.5e-5 (E1), 2.3e-6 (E2, W1, W2) kg m^2 with
  gear ratio 50 (inferred from the link-side values 0.75 / 0.2125 / 0.00575 kg m^2).
  Joint damping (viscous, N m s/rad): ~2 % of the effort cap per rad/s (est). Coulomb
  friction is not in this file: Drake's MultibodyPlant ignores URDF joint friction, so
  vfdrake.systems.JointVelocityServo adds it (coulomb_friction_fraction; the scenarios use
  4 % of each effort cap, sheet 3-5 %, est).
-->
<robot name="pa10_6c" xmlns:drake="http://drake.mit.edu">

  <material name="pa10_white"><color rgba="0.92 0.92 0.90 1"/></material>
  <material name="pa10_blue"><color rgba="0.20 0.35 0.65 1"/></material>
  <material name="pa10_grey"><color rgba="0.45 0.45 0.48 1"/></material>
  <material name="mini45_silver"><color rgba="0.75 0.75 0.78 1"/></material>
  <material name="handle_orange"><color rgba="0.95 0.55 0.15 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.075"/>
      <mass value="3.04"/>
      <inertia ixx="0.019" ixy="0" ixz="0" iyy="0.019" iyz="0" izz="0.018"/>  <!-- (est) -->
    </inertial>
    <visual>
      <origin xyz="0 0 0.1"/>
      <geometry><cylinder radius="0.09" length="0.2"/></geometry>
      <material name="pa10_grey"/>
    </visual>
  </link>

  <joint name="S1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.200"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.08923" upper="3.08923" velocity="1.0" effort="200"/>  <!-- +-177 deg -->
    <dynamics damping="4.0"/>  <!-- (est) -->
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.052"/>
      <mass value="9.78"/>
      <inertia ixx="0.071" ixy="0" ixz="0" iyy="0.071" iyz="0" izz="0.040"/>  <!-- (est) -->
    </inertial>
    <visual>
      <origin xyz="0 0 0.0"/>
      <geometry><cylinder radius="0.075" length="0.2"/></geometry>
      <material name="pa10_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.117" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.08" length="0.18"/></geometry>
      <material name="pa10_blue"/>
    </visual>
  </link>

  <joint name="S2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.117"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.58825" upper="1.58825" velocity="1.0" effort="200"/>  <!-- +-91 deg -->
    <dynamics damping="4.0"/>  <!-- (est) -->
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.149"/>
      <mass value="11.92"/>  <!-- 7C links 2+3 (est, probably high) -->
      <inertia ixx="0.281" ixy="0" ixz="0" iyy="0.277" iyz="0" izz="0.032"/>  <!-- (est) -->
    </inertial>
    <visual>
      <origin xyz="0 0 0.225"/>
      <geometry><cylinder radius="0.06" length="0.33"/></geometry>
      <material name="pa10_white"/>
    </visual>
  </link>

  <joint name="E1" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.450"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.39110" upper="2.39110" velocity="2.0" effort="80"/>  <!-- +-137 deg -->
    <dynamics damping="1.6"/>  <!-- (est) -->
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.0446"/>
      <mass value="4.31"/>
      <inertia ixx="0.0091" ixy="0" ixz="0" iyy="0.0078" iyz="0" izz="0.0091"/>  <!-- (est) -->
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.065" length="0.15"/></geometry>
      <material name="pa10_blue"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.12"/>
      <geometry><cylinder radius="0.055" length="0.2"/></geometry>
      <material name="pa10_white"/>
    </visual>
  </link>

  <joint name="E2" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.220"/>  <!-- placement along the forearm (est) -->
    <axis xyz="0 0 1"/>
    <limit lower="-4.45059" upper="4.45059" velocity="6.28319" effort="15"/>  <!-- +-255 deg -->
    <dynamics damping="0.3"/>  <!-- (est) -->
  </joint>

  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.094"/>
      <mass value="3.45"/>
      <inertia ixx="0.026" ixy="0" ixz="0" iyy="0.026" iyz="0" izz="0.0045"/>  <!-- (est) -->
    </inertial>
    <visual>
      <origin xyz="0 0 0.11"/>
      <geometry><cylinder radius="0.05" length="0.22"/></geometry>
      <material name="pa10_white"/>
    </visual>
  </link>

  <joint name="W1" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.260"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.87979" upper="2.87979" velocity="6.28319" effort="15"/>  <!-- +-165 deg -->
    <dynamics damping="0.3"/>  <!-- (est) -->
  </joint>

  <link name="link5">
    <inertial>
      <origin xyz="0 0 -0.0315"/>
      <mass value="1.46"/>
      <inertia ixx="0.0017" ixy="0" ixz="0" iyy="0.0015" iyz="0" izz="0.0017"/>  <!-- (est) -->
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
      <material name="pa10_blue"/>
    </visual>
  </link>

  <joint name="W2" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.070"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28319" upper="6.28319" velocity="6.28319" effort="10"/>  <!-- +-360 deg -->
    <dynamics damping="0.2"/>  <!-- (est) -->
  </joint>

  <!-- link6: body frame E at the flange face (ISO-9409-1-63-4-M6, outer diameter 98 mm). -->
  <link name="link6">
    <inertial>
      <origin xyz="0 0 -0.0205"/>
      <mass value="0.24"/>
      <inertia ixx="1.5e-4" ixy="0" ixz="0" iyy="1.5e-4" iyz="0" izz="2.9e-4"/>  <!-- (est) -->
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015"/>
      <geometry><cylinder radius="0.049" length="0.03"/></geometry>
      <material name="pa10_grey"/>
    </visual>
  </link>

  <joint name="flange_to_mini45" type="fixed">
    <parent link="link6"/>
    <child link="mini45"/>
    <origin xyz="0 0 0"/>
  </joint>

  <!-- ATI mini45: diameter 45 mm, height 15.7 mm, 91.7 g (datasheet); solid cylinder. -->
  <link name="mini45">
    <inertial>
      <origin xyz="0 0 0.00785"/>
      <mass value="0.0917"/>
      <inertia ixx="1.35e-5" ixy="0" ixz="0" iyy="1.35e-5" iyz="0" izz="2.32e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.00785"/>
      <geometry><cylinder radius="0.0225" length="0.0157"/></geometry>
      <material name="mini45_silver"/>
    </visual>
  </link>

  <!-- The tool_handle frame IS the sensor measuring frame S: at the mini45's tool-side face,
       z along the flange axis. The plant's reaction force at this weld is the wrench the
       sensor exerts on the tool, at S, in S. -->
  <joint name="mini45_to_tool" type="fixed">
    <parent link="mini45"/>
    <child link="tool_handle"/>
    <origin xyz="0 0 0.0157"/>
  </joint>

  <!-- Tool handle (est): 0.45 kg, COM 70 mm beyond the sensor face, a 140 mm long cylinder of
       radius 20 mm; its tip (z = 0.140 m in S) is the TCP of the pivot experiment. -->
  <link name="tool_handle">
    <inertial>
      <origin xyz="0 0 0.070"/>
      <mass value="0.45"/>
      <inertia ixx="7.8e-4" ixy="0" ixz="0" iyy="7.8e-4" iyz="0" izz="9.0e-5"/>  <!-- (est) -->
    </inertial>
    <visual>
      <origin xyz="0 0 0.070"/>
      <geometry><cylinder radius="0.02" length="0.140"/></geometry>
      <material name="handle_orange"/>
    </visual>
  </link>

  <transmission name="S1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="S1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="S1_motor">
      <drake:rotor_inertia value="3.0e-4"/>
      <drake:gear_ratio value="50"/>
    </actuator>
  </transmission>
  <transmission name="S2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="S2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="S2_motor">
      <drake:rotor_inertia value="3.0e-4"/>
      <drake:gear_ratio value="50"/>
    </actuator>
  </transmission>
  <transmission name="E1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="E1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="E1_motor">
      <drake:rotor_inertia value="8.5e-5"/>
      <drake:gear_ratio value="50"/>
    </actuator>
  </transmission>
  <transmission name="E2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="E2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="E2_motor">
      <drake:rotor_inertia value="2.3e-6"/>
      <drake:gear_ratio value="50"/>
    </actuator>
  </transmission>
  <transmission name="W1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="W1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="W1_motor">
      <drake:rotor_inertia value="2.3e-6"/>
      <drake:gear_ratio value="50"/>
    </actuator>
  </transmission>
  <transmission name="W2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="W2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="W2_motor">
      <drake:rotor_inertia value="2.3e-6"/>
      <drake:gear_ratio value="50"/>
    </actuator>
  </transmission>
</robot>
