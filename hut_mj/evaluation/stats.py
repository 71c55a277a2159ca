"""Statistics every experiment reports: paired differences with their standard errors, and
confidence bands of a mean over seeds. One place, so that the mission, the mode experiment, the
followers harness and the learning curves compute them alike."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def paired_stats(differences) -> dict[str, Any]:
    """Mean and standard error of paired differences (the finite ones), and how many.

    Returns:
        ``{"mean", "se", "n"}``; ``mean`` and ``se`` are None without a difference, ``se`` 0 with one.
    """
    d = np.asarray(differences, float)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return {"mean": None, "se": None, "n": 0}
    return {"mean": float(d.mean()), "se": float(d.std(ddof=1) / math.sqrt(d.size)) if d.size > 1 else 0.0,
            "n": int(d.size)}


def confidence_half_width(values: np.ndarray, level: float = 0.95) -> np.ndarray:
    """Half-width of the ``level`` confidence interval of the mean over axis 0 (Student's t
    on the sample std over axis 0); 0 with a single row."""
    from scipy import stats

    values = np.asarray(values, float)
    n = values.shape[0]
    if n < 2:
        return np.zeros(values.shape[1:])
    return stats.t.ppf(0.5 + level / 2, n - 1) * values.std(0, ddof=1) / np.sqrt(n)
