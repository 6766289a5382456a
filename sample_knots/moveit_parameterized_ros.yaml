# A ROS 2 trajectory_msgs/JointTrajectory as another planner's time parameterization
# writes it (`ros2 topic echo --once /planned_trajectory`): knot times off any
# sample grid (1.233333333 s), and velocities and accelerations on every point
# (here from a cubic spline through the points).  Positions in rad.
header:
  stamp:
    sec: 0
    nanosec: 0
  frame_id: ''
joint_names: [j1, j2, j3, j4, j5, j6]
points:
- positions: [0.17453292519943295, 0.26179938779914941, 0.78539816339744828, 0.087266462599716474, 0.17453292519943295, 0.10471975511965978]
  velocities: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  accelerations: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  effort: []
  time_from_start: {sec: 0, nanosec: 0}
- positions: [0.69813170079773179, 0.43633231299858238, -0.3490658503988659, 0.52359877559829882, 1.0471975511965976, -0.69813170079773179]
  velocities: [0.691694, -0.231717, -0.482163, 0.596652, 0.369235, 0.142074]
  accelerations: [0.178003, -1.439957, 2.911104, 0.213981, -2.244694, 3.627616]
  effort: []
  time_from_start: {sec: 1, nanosec: 233333333}
- positions: [1.3962634015954636, -0.17453292519943295, 0.3490658503988659, 1.0471975511965976, 0.3490658503988659, 0.52359877559829882]
  velocities: [0.205002, -0.134482, 0.867304, -0.05164, -1.052401, 0.450599]
  accelerations: [-0.967232, 1.597635, -0.722779, -1.265265, -0.060661, -3.127304]
  effort: []
  time_from_start: {sec: 2, nanosec: 466666667}
- positions: [1.0471975511965976, 0.3490658503988659, 1.0471975511965976, 0.3490658503988659, -0.52359877559829882, 0]
  velocities: [-0.662624, 0.557373, 0.409264, -0.814631, 0.019511, -0.246314]
  accelerations: [-0.43973, -0.475708, -0.019988, 0.027983, 1.798896, 1.997175]
  effort: []
  time_from_start: {sec: 3, nanosec: 700000000}
- positions: [0.3490658503988659, 0.69813170079773179, 1.3962634015954636, -0.3490658503988659, 0, 0.3490658503988659]
  velocities: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  accelerations: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  effort: []
  time_from_start: {sec: 5, nanosec: 0}
---
