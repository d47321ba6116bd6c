# Franka Emika Panda: the joint limits of libfranka's documentation, "Robot and interface
# specifications" (https://frankaemika.github.io/docs/control_parameters.html, "Limits for
# Panda"), in MoveIt's joint_limits.yaml layout (ros2_control's key names for effort).
#
# Units: position rad, velocity rad/s, acceleration rad/s^2, jerk rad/s^3, effort N*m,
# effort rate N*m/s. has_effort_rate_limits / max_effort_rate (libfranka's limit on the rate of
# the commanded joint torque) are redundant_toc's extension of the format, which MoveIt does not
# read (see redundant_toc/model/limits_file.py).
#
# These are the robot's limits as libfranka enforces them (no scaling factors: the motion is as
# fast as the limits allow). The joint names are those of franka_description's URDF.
joint_limits:
  panda_joint1:
    has_position_limits: true
    min_position: -2.8973
    max_position: 2.8973
    has_velocity_limits: true
    max_velocity: 2.175
    has_acceleration_limits: true
    max_acceleration: 15.0
    has_jerk_limits: true
    max_jerk: 7500.0
    has_effort_limits: true
    max_effort: 87.0
    has_effort_rate_limits: true
    max_effort_rate: 1000.0
  panda_joint2:
    has_position_limits: true
    min_position: -1.7628
    max_position: 1.7628
    has_velocity_limits: true
    max_velocity: 2.175
    has_acceleration_limits: true
    max_acceleration: 7.5
    has_jerk_limits: true
    max_jerk: 3750.0
    has_effort_limits: true
    max_effort: 87.0
    has_effort_rate_limits: true
    max_effort_rate: 1000.0
  panda_joint3:
    has_position_limits: true
    min_position: -2.8973
    max_position: 2.8973
    has_velocity_limits: true
    max_velocity: 2.175
    has_acceleration_limits: true
    max_acceleration: 10.0
    has_jerk_limits: true
    max_jerk: 5000.0
    has_effort_limits: true
    max_effort: 87.0
    has_effort_rate_limits: true
    max_effort_rate: 1000.0
  panda_joint4:
    has_position_limits: true
    min_position: -3.0718
    max_position: -0.0698
    has_velocity_limits: true
    max_velocity: 2.175
    has_acceleration_limits: true
    max_acceleration: 12.5
    has_jerk_limits: true
    max_jerk: 6250.0
    has_effort_limits: true
    max_effort: 87.0
    has_effort_rate_limits: true
    max_effort_rate: 1000.0
  panda_joint5:
    has_position_limits: true
    min_position: -2.8973
    max_position: 2.8973
    has_velocity_limits: true
    max_velocity: 2.61
    has_acceleration_limits: true
    max_acceleration: 15.0
    has_jerk_limits: true
    max_jerk: 7500.0
    has_effort_limits: true
    max_effort: 12.0
    has_effort_rate_limits: true
    max_effort_rate: 1000.0
  panda_joint6:
    has_position_limits: true
    min_position: -0.0175
    max_position: 3.7525
    has_velocity_limits: true
    max_velocity: 2.61
    has_acceleration_limits: true
    max_acceleration: 20.0
    has_jerk_limits: true
    max_jerk: 10000.0
    has_effort_limits: true
    max_effort: 12.0
    has_effort_rate_limits: true
    max_effort_rate: 1000.0
  panda_joint7:
    has_position_limits: true
    min_position: -2.8973
    max_position: 2.8973
    has_velocity_limits: true
    max_velocity: 2.61
    has_acceleration_limits: true
    max_acceleration: 20.0
    has_jerk_limits: true
    max_jerk: 10000.0
    has_effort_limits: true
    max_effort: 12.0
    has_effort_rate_limits: true
    max_effort_rate: 1000.0
