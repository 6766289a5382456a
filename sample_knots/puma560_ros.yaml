# The PUMA 560 knots of puma560.yaml (Simon 1993, Table 1) as a ROS 2
# trajectory_msgs/JointTrajectory, the way `ros2 topic echo --once` prints it:
# positions in rad (deg * pi/180, 17 significant digits), one point every 5 s,
# at rest at both ends.
header:
  stamp:
    sec: 0
    nanosec: 0
  frame_id: ''
joint_names:
- j1
- j2
- j3
- j4
- j5
- j6
points:
- positions:
  - 0.17453292519943295
  - 0.26179938779914941
  - 0.78539816339744828
  - 0.087266462599716474
  - 0.17453292519943295
  - 0.10471975511965977
  velocities:
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  accelerations:
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  effort: []
  time_from_start:
    sec: 0
    nanosec: 0
- positions:
  - 1.0471975511965976
  - 0.43633231299858238
  - 3.1415926535897931
  - 0.3490658503988659
  - 0.52359877559829882
  - 0.69813170079773179
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 5
    nanosec: 0
- positions:
  - 1.3089969389957472
  - 0.52359877559829882
  - 3.4906585039886591
  - 1.0471975511965976
  - -0.69813170079773179
  - 1.3962634015954636
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 10
    nanosec: 0
- positions:
  - 2.2689280275926285
  - -0.78539816339744828
  - 2.0943951023931953
  - 1.9198621771937625
  - -1.0471975511965976
  - 1.2217304763960306
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 15
    nanosec: 0
- positions:
  - 1.9198621771937625
  - -0.95993108859688125
  - 0.26179938779914941
  - 0.3490658503988659
  - 0.17453292519943295
  - -0.17453292519943295
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 20
    nanosec: 0
- positions:
  - 1.7453292519943295
  - -1.2217304763960306
  - -0.17453292519943295
  - 1.0471975511965976
  - 0.87266462599716477
  - 0.17453292519943295
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 25
    nanosec: 0
- positions:
  - -0.17453292519943295
  - -0.17453292519943295
  - 1.7453292519943295
  - -1.7453292519943295
  - -0.69813170079773179
  - 0.52359877559829882
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 30
    nanosec: 0
- positions:
  - -0.87266462599716477
  - 0.17453292519943295
  - 0.87266462599716477
  - -0.52359877559829882
  - 0.17453292519943295
  - 0.3490658503988659
  velocities:
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  accelerations:
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  effort: []
  time_from_start:
    sec: 35
    nanosec: 0
---
