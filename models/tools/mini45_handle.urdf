<?xml version="1.0"?>
<!--
  The PA10 model's wrist tool on its own, to mount on any arm's flange E (vfdrake.robots.arm,
  wrench_source: ft_sensor): an ATI mini45 F/T sensor and the tool handle, values as in
  ../pa10/pa10_6c.urdf (mini45: datasheet; handle: est). The mini45 link's frame is welded to
  E; the tool_handle frame is the sensor's measuring frame S, 15.7 mm out along z of E; the
  weld mini45_to_tool carries the wrench the sensor measures (its reaction force).
-->
<robot name="mini45_handle">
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
      <material name="mini45_silver"><color rgba="0.75 0.75 0.78 1"/></material>
    </visual>
  </link>
  <joint name="mini45_to_tool" type="fixed">
    <parent link="mini45"/>
    <child link="tool_handle"/>
    <origin xyz="0 0 0.0157"/>
  </joint>
  <!-- Tool handle (est): 0.45 kg, COM 70 mm beyond the sensor face, a 140 mm long cylinder of
       radius 20 mm; its tip (z = 0.140 m in S) is the TCP of `tcp: tool_tip`. -->
  <link name="tool_handle">
    <inertial>
      <origin xyz="0 0 0.070"/>
      <mass value="0.45"/>
      <inertia ixx="7.8e-4" ixy="0" ixz="0" iyy="7.8e-4" iyz="0" izz="9.0e-5"/>  <!-- (est) -->
    </inertial>
    <visual>
      <origin xyz="0 0 0.070"/>
      <geometry><cylinder radius="0.02" length="0.140"/></geometry>
      <material name="handle_orange"><color rgba="0.95 0.55 0.15 1"/></material>
    </visual>
  </link>
</robot>
