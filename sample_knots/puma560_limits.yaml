# The PUMA 560 knots of Simon (1993), Table 1, at a 1 kHz controller rate with joint limits:
# `minjerk plan sample_knots/puma560_limits.yaml --retime time` finds the shortest motion that
# keeps every limit; `--fit-duration` the shortest that only stretches the paper's equal spacing.
name: PUMA 560 knots with joint limits (1 kHz)
units: deg
joints: [j1, j2, j3, j4, j5, j6]
sample_period: 0.001
duration: 35.0
knots:
  - [10, 15, 45, 5, 10, 6]
  - [60, 25, 180, 20, 30, 40]
  - [75, 30, 200, 60, -40, 80]
  - [130, -45, 120, 110, -60, 70]
  - [110, -55, 15, 20, 10, -10]
  - [100, -70, -10, 60, 50, 10]
  - [-10, -10, 100, -100, -40, 30]
  - [-50, 10, 50, -30, 10, 20]
limits:
  j1: {velocity: 150, acceleration: 300, jerk: 1500}
  j2: {velocity: 150, acceleration: 300, jerk: 1500}
  j3: {velocity: 150, acceleration: 300, jerk: 1500}
  j4: {velocity: 300, acceleration: 600, jerk: 3000}
  j5: {velocity: 300, acceleration: 600, jerk: 3000}
  j6: {velocity: 300, acceleration: 600, jerk: 3000}
