# The 7-DOF test arm with the one-finger test gripper at its flange: an arm with an extra
# actuated joint on the same plant, in its own model instance (as Drake's iiwa + WSG
# stations have it). Test-only.
directives:
- add_model:
    name: test_arm7
    file: package://vfdrake/test_arms/test_arm7.urdf
- add_weld:
    parent: world
    child: test_arm7::base_link
- add_model:
    name: finger
    file: package://vfdrake/test_arms/finger.urdf
- add_weld:
    parent: test_arm7::link7
    child: finger::finger_base
