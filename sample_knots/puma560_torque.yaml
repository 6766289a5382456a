# The PUMA 560 knots of Simon (1993), Table 1 (as puma560.yaml), over 7 s, with the arm's
# rigid-body dynamics: puma560_dynamics.urdf holds the link inertias and rated torques,
# and the dynamics: section what a URDF cannot hold.  docs/dynamics.md has the formulation.
#   minjerk plan sample_knots/puma560_torque.yaml --solver torque-change
# lowers 1/2 int |dtau/dt|^2 dt by about 23 % against the minimum-jerk plan.
name: PUMA 560 knots with dynamics (7 s)
units: deg
joints: [j1, j2, j3, j4, j5, j6]
sample_period: 0.01
duration: 7.0
knots:
  - [10, 15, 45, 5, 10, 6]
  - [60, 25, 180, 20, 30, 40]
  - [75, 30, 200, 60, -40, 80]
  - [130, -45, 120, 110, -60, 70]
  - [110, -55, 15, 20, 10, -10]
  - [100, -70, -10, 60, 50, 10]
  - [-10, -10, 100, -100, -40, 30]
  - [-50, 10, 50, -30, 10, 20]
urdf: puma560_dynamics.urdf
dynamics:
  # rotor inertia reflected through the gears, G^2 Jm [kg m^2] (Armstrong et al. 1986:
  # G = -62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686; Jm = 200e-6 (j1..j3), 33e-6 (j4..j6))
  armature: {j1: 0.78403, j2: 2.324815, j3: 0.576873, j4: 0.190791, j5: 0.170706, j6: 0.194065}
  gravity: [0, 0, -9.81]     # m/s^2, in the URDF's base_link frame
  # payload: {mass: 1.0, com: [0, 0, 0.1]}   # a load on link 6 [kg, m in j6's frame]
