"""Continuous trajectories: the quintic spline (the continuous optimum) and the
minimum-jerk trigonometric spline the paper compares against."""

__all__: list[str] = []
