"""hut_mj.evaluation.stats: the statistics every experiment reports, checked by hand."""

import math

import numpy as np
import pytest

from hut_mj.evaluation.stats import confidence_half_width, paired_stats


def test_paired_stats_by_hand():
    r = paired_stats([1.0, 0.0, 2.0, -1.0, float("nan"), float("inf")])  # non-finite dropped
    assert r["n"] == 4 and r["mean"] == pytest.approx(0.5)
    assert r["se"] == pytest.approx(math.sqrt(((0.5**2) * 2 + 1.5**2 * 2) / 3) / 2)
    assert paired_stats([3.0]) == {"mean": 3.0, "se": 0.0, "n": 1}
    assert paired_stats([]) == {"mean": None, "se": None, "n": 0}


def test_confidence_half_width_is_students_t():
    values = np.array([[1.0, 10.0], [2.0, 10.0], [4.0, 10.0], [5.0, 10.0], [3.0, 10.0]])
    band = confidence_half_width(values)
    # five seeds: t(0.975, 4) = 2.776; column 0 has sample std sqrt(2.5); column 1 does not vary
    assert band[0] == pytest.approx(2.7764451 * math.sqrt(2.5) / math.sqrt(5), rel=1e-6)
    assert band[1] == 0.0
    assert confidence_half_width(values, level=0.99)[0] > band[0]
    assert np.all(confidence_half_width(values[:1]) == 0.0)  # one seed: no band
