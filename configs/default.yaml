# minjerk default configuration: every solver parameter that exists, with its default.
# Generated from minjerk_cli/io/config.py (SCHEMA); tests keep this file identical to it.
# Use:  minjerk plan KNOTS --config FILE   (FILE may hold any subset of these keys)
#       minjerk plan KNOTS --set section.key=value

exact:
  # auto | piecewise | banded. piecewise: kernel pieces per knot interval, accurate at any
  # sampling rate. banded: Cholesky in the sample basis, allowed only up to 20 samples per knot
  # interval (its condition number grows like M^6). auto = banded where it is accurate to 1e-10
  # of the span (at most 20 samples per interval, no run of 50,000 samples without a fixed
  # sample of each parity: docs/exact_solver.md), else piecewise
  method: auto

network:
  # rk4 | stiff. rk4 = classical fourth-order Runge-Kutta with a fixed step, as in the paper
  # (section 4); stiff = implicit (scipy solve_ivp, see stiff_method) for fine grids
  integrator: rk4
  # RK4 step in network time units (the paper: 5 msec, section 4)
  step: 0.005
  # c of Eq. (24): one positive number for every constraint, or a list of L+2 numbers in sample
  # order (theta_1, theta_2, interior knots, theta_N-2, theta_N-1)
  constraint_weight: 1.0
  # relative to each joint's knot span: converged when max|dtheta/dt|, max|g| and the distance
  # max|theta - theta*| to the network's fixed point (the exact optimum) are all below this
  # times the span
  tolerance: 1.0e-9
  # stop at this network time even if not converged (reported as converged: false; minjerk plan
  # then exits 3 unless --allow-unconverged); at most 1e12
  max_time: 100000.0
  # initial theta: trig (the paper's choice: the minimum-jerk trigonometric spline), quintic,
  # linear or zeros
  init: trig
  # initial value of every lambda neuron (the paper: 0)
  lambda_initial: 0.0
  # rk4: steps between convergence checks (and energy records) early in a run; later checks are
  # spaced by at most 1/64 of the elapsed steps
  check_every: 64
  # rk4: largest neuron count for which the RK4 map is powered as a matrix (many steps at once,
  # dense: at most 8192); above it the network is stepped one step at a time
  dense_limit: 1024
  # rk4 stepped one step at a time: refuse runs whose neurons x steps would exceed this
  max_neuron_steps: 2.0e+10
  # stiff: BDF or Radau (scipy.integrate.solve_ivp)
  stiff_method: BDF
  # stiff: relative tolerance of the implicit integrator (>= 1e-13); the run stops at the
  # network's fixed point, so integration error does not accumulate there, and tighter values
  # only shrink the steps (at M = 20, 1e-10 does not finish in 300 s)
  rtol: 1.0e-6
  # stiff: absolute tolerance of the implicit integrator
  atol: 1.0e-6

annealing:
  # restart the converged network from perturbed states (section 3)
  enabled: true
  # how many further minima to find after the first (the paper: 10; at most 1000)
  restarts: 10
  # largest perturbation, as an RMS over the theta neurons in the knot units: each restart adds
  # r*u*sqrt(n) with u uniform on the unit sphere and r uniform in [0, perturbation] (at most
  # 1e6)
  perturbation: 10.0
  # random seed for the perturbations (same seed, same run; >= 0)
  seed: 0

limits:
  # auto | keep | report-only. keep: plan the least jerk within the joint limits for all t
  # (position, velocity, acceleration, jerk; methods that can: quintic); auto = keep where the
  # method can and limits are known, else report; report-only = plan, then report violations
  mode: auto
  # keep: pieces per knot interval of the kept-limits quintic B-spline (the cost at twice this
  # is reported as the discretization gap); 1 to 64
  refine: 8
  # keep: the sparse QP solver (clarabel: interior point, chosen by measurement in
  # docs/limits.md; osqp and proxsuite if installed)
  solver: clarabel

torque_change:
  # rho: the torque-change method minimizes 1/2 int |dtau/dt|^2 + mu 1/2 int |jerk|^2 with mu =
  # rho C_tau / C_jerk of the minimum-jerk plan; 0 only when asked (ill-posed where a joint
  # barely changes any torque, docs/dynamics.md)
  jerk_weight: 0.01
  # how many starts: the quintic's knot velocities and accelerations, then perturbed ones (the
  # paper's annealing restarts); the best is kept and the spread between them reported; 1 to 100
  starts: 1
  # size of a further start's Gaussian perturbation, times each joint's largest knot velocity
  # and acceleration
  start_scale: 0.5
  # random seed for the perturbed starts (>= 0)
  start_seed: 0

soft:
  # w: the soft solver minimizes sum S_i^2 + (w/2) sum (theta_k - phi_k)^2 over the interior
  # knots (the paper's objective and the penalty its constraint weight c applies); end values
  # and rest samples stay exact; at most 1e12 (for exact knots use the exact solver)
  knot_weight: 1.0
