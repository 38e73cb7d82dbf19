"""settling()'s median of the sample steps is numpy's median (written out so that numpy.ma stays unimported)."""

from __future__ import annotations

import numpy as np
import pytest

from magstab.validation.claims import _median


@pytest.mark.parametrize("n", [1, 2, 3, 6, 7, 100, 1001])
def test_median_is_numpys(n) -> None:
    rng = np.random.default_rng(n)
    for _ in range(20):
        v = rng.normal(size=n) * rng.lognormal()
        assert _median(v) == float(np.median(v))
    steps = np.diff(np.r_[0.0:50.0:0.5, 50.25])  # a run's steps: equal but the last
    assert _median(steps) == float(np.median(steps))
