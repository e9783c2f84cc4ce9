<?xml version="1.0"?>
<!-- Test-only one-finger gripper (not a real hand): a base and a finger sliding along its x
     on one actuated prismatic joint, for the tests of an arm with extra joints on the same
     plant (test_arm7_finger.dmd.yaml welds it to the 7-DOF test arm's flange). Primitive
     geometry, est inertias. -->
<robot name="finger">
  <link name="finger_base">
    <inertial><origin xyz="0 0 0.01"/><mass value="0.2"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00003"/></inertial>
    <visual><origin xyz="0 0 0.01"/><geometry><box size="0.06 0.02 0.02"/></geometry></visual>
  </link>
  <link name="finger">
    <inertial><origin xyz="0 0 0.03"/><mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.000002"/></inertial>
    <visual><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.01 0.04"/></geometry></visual>
  </link>
  <!-- Its start, 0, is mid-stroke (away from the limits). -->
  <joint name="finger_joint" type="prismatic">
    <parent link="finger_base"/><child link="finger"/>
    <origin xyz="0 0 0.02"/><axis xyz="1 0 0"/>
    <limit lower="-0.02" upper="0.02" velocity="0.1" effort="20"/>
  </joint>
  <transmission name="finger_transmission"><type>transmission_interface/SimpleTransmission</type><joint name="finger_joint"><hardwareInterface>EffortJointInterface</hardwareInterface></joint><actuator name="finger_motor"/></transmission>
</robot>
