"""The scoring as it was before the tiled sweep of ``minjerk_cli.core.metrics``: whole-array numpy.

Kept only so ``bench_score.py`` can time it beside the current code on the same
data; the figures it computes are the same ones (``score_samples`` returns them).
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.model.problem import discrete_cost


def differences(samples: np.ndarray, h: float) -> dict[str, np.ndarray]:
    ext = np.concatenate([samples[:1], samples[:1], samples, samples[-1:], samples[-1:]], axis=0)
    m = samples.shape[0]
    prev2, prev1, mid, next1, next2 = (ext[i:i + m] for i in range(5))
    velocity = next1 - prev1
    velocity *= 1.0 / (2.0 * h)
    acceleration = next1 + prev1
    acceleration -= 2.0 * mid
    acceleration *= 1.0 / h**2
    jerk = next2 - prev2
    jerk += 2.0 * (prev1 - next1)
    jerk *= 1.0 / (2.0 * h**3)
    return {"velocity": velocity, "acceleration": acceleration, "jerk": jerk}


def _peaks(values: np.ndarray, times: np.ndarray):
    hi = values.max(axis=0)
    lo = values.min(axis=0)
    neg = -lo > hi
    where = np.where(neg, np.argmin(values, axis=0), np.argmax(values, axis=0))
    return np.where(neg, -lo, hi), times[where]


def score_samples(problem, samples: np.ndarray) -> dict:
    """The sampled figures of a score (no continuous form, no limits), the previous way."""
    h, times = problem.h, problem.times
    derivatives = differences(samples, h)
    errors = samples[problem.knot_index] - problem.values
    peaks = {name: _peaks(d, times) for name, d in derivatives.items()}
    ext = np.concatenate([samples[:1]] * 3 + [samples] + [samples[-1:]] * 3, axis=0)
    d3 = ext[3:] - ext[:-3]
    d3 += 3.0 * (ext[1:-2] - ext[2:-1])
    scale = 1.0 / h**3
    d6 = d3[3:] - d3[:-3]
    d6 += 3.0 * (d3[1:-2] - d3[2:-1])
    return {
        "cost": discrete_cost(samples, h),
        "cost_controller": 0.5 * h * scale**2 * np.einsum("ik,ik->k", d3, d3),
        "peak_jerk_controller": _peaks(d3, np.zeros(d3.shape[0]))[0] * scale,
        "zigzag_max": _peaks(d6, np.zeros(d6.shape[0]))[0] / 64.0,
        "knot_error_max": np.max(np.abs(errors), axis=0),
        "peak": peaks,
        "position_min": samples.min(axis=0),
        "position_max": samples.max(axis=0),
    }
