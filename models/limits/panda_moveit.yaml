# Franka Emika Panda as MoveIt configures it: a joint_limits.yaml in the layout of
# panda_moveit_config (moveit_resources), with its conservative accelerations (a quarter of
# libfranka's) and its default scaling factors.
#
# joint_limits.yaml allows the dynamics properties specified in the URDF to be overwritten or
# augmented as needed. Units: velocity rad/s, acceleration rad/s^2, jerk rad/s^3.

# MoveIt's per-request planning defaults, not robot limits: redundant_toc reads them and applies
# them only when asked (robot.apply_scaling_factors = true).
default_velocity_scaling_factor: 0.1
default_acceleration_scaling_factor: 0.1

# max_jerk: 300 is MoveIt's way of keeping libfranka's jerk check from firing, far below
# libfranka's own limits of 3750 to 10000 rad/s^3 (franka_panda.yaml).
joint_limits:
  panda_joint1:
    has_velocity_limits: true
    max_velocity: 2.175
    has_acceleration_limits: true
    max_acceleration: 3.75
    has_jerk_limits: true
    max_jerk: 300.0
  panda_joint2:
    has_velocity_limits: true
    max_velocity: 2.175
    has_acceleration_limits: true
    max_acceleration: 1.875
    has_jerk_limits: true
    max_jerk: 300.0
  panda_joint3:
    has_velocity_limits: true
    max_velocity: 2.175
    has_acceleration_limits: true
    max_acceleration: 2.5
    has_jerk_limits: true
    max_jerk: 300.0
  panda_joint4:
    has_velocity_limits: true
    max_velocity: 2.175
    has_acceleration_limits: true
    max_acceleration: 3.125
    has_jerk_limits: true
    max_jerk: 300.0
  panda_joint5:
    has_velocity_limits: true
    max_velocity: 2.61
    has_acceleration_limits: true
    max_acceleration: 3.75
    has_jerk_limits: true
    max_jerk: 300.0
  panda_joint6:
    has_velocity_limits: true
    max_velocity: 2.61
    has_acceleration_limits: true
    max_acceleration: 5.0
    has_jerk_limits: true
    max_jerk: 300.0
  panda_joint7:
    has_velocity_limits: true
    max_velocity: 2.61
    has_acceleration_limits: true
    max_acceleration: 5.0
    has_jerk_limits: true
    max_jerk: 300.0
  # the fingers are not part of the arm (redundant_toc locks them): ignored
  panda_finger_joint1:
    has_velocity_limits: true
    max_velocity: 0.1
    has_acceleration_limits: false
    max_acceleration: 0.0
  panda_finger_joint2:
    has_velocity_limits: true
    max_velocity: 0.1
    has_acceleration_limits: false
    max_acceleration: 0.0
