# MoveIt joint limits for the PUMA 560 of puma560.urdf (SI units: rad/s,
# rad/s^2, rad/s^3).  As in MoveIt, a value counts only when its has_*_limits
# flag is true, and a value given here overrides the URDF's.  The shoulder and
# elbow keep the URDF's 0.35 rad/s; the wrist roll j6 is slowed to 1.0 rad/s.
# The acceleration and jerk limits are generous: the PUMA knots planned over
# 35 s peak at 0.46 rad/s^2 and 0.38 rad/s^3, and stretching the plan to meet
# the velocity limits only lowers them.
default_velocity_scaling_factor: 0.1
default_acceleration_scaling_factor: 0.1

joint_limits:
  j1:
    has_velocity_limits: false
    max_velocity: 0.35
    has_acceleration_limits: true
    max_acceleration: 0.6
    has_jerk_limits: true
    max_jerk: 1.0
  j2:
    has_velocity_limits: false
    max_velocity: 0.35
    has_acceleration_limits: true
    max_acceleration: 0.6
    has_jerk_limits: true
    max_jerk: 1.0
  j3:
    has_velocity_limits: false
    max_velocity: 0.35
    has_acceleration_limits: true
    max_acceleration: 0.6
    has_jerk_limits: true
    max_jerk: 1.0
  j4:
    has_velocity_limits: false
    max_velocity: 2.5
    has_acceleration_limits: true
    max_acceleration: 1.2
    has_jerk_limits: true
    max_jerk: 2.0
  j5:
    has_velocity_limits: false
    max_velocity: 2.5
    has_acceleration_limits: true
    max_acceleration: 1.2
    has_jerk_limits: true
    max_jerk: 2.0
  j6:
    has_velocity_limits: true
    max_velocity: 1.0
    has_acceleration_limits: false
    max_acceleration: 0
    has_jerk_limits: false
    max_jerk: 0
