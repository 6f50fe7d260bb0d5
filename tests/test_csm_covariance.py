"""The score covariance of an exhaustive volume, in one pass, against the candidate list it replaces."""

import numpy as np

from baselines.csm import covariance as cv
from baselines.csm.search import best_of_volume, search_window, volume_above


def test_volume_covariance_equals_the_moments_of_the_listed_candidates():
    rng = np.random.default_rng(0)
    w = search_window(rng.normal(size=(50, 2)) * 3.0, 0.02, 0.1, 3.0)
    shape = (w.num_angles, w.num_offsets, w.num_offsets)
    for trial in range(6):
        # a peak with a correlated spread plus noise: a few hundred candidates above the cut
        k, r, c = np.meshgrid(*(np.arange(s) - s // 2 for s in shape), indexing="ij")
        a, b = rng.normal(size=2)
        vol = (10_000_000 - 200_000 * ((k + a * r) ** 2 + (r + b * c) ** 2 + c * c)
               + rng.integers(0, 300_000, size=shape))
        vol = np.maximum(vol, 0).astype(np.int32)
        best, idx = best_of_volume(vol)
        threshold = best - cv.score_drop(0.1, 0.001)
        leaves, complete = volume_above(vol, threshold, 200_000)
        assert complete and 1 < len(leaves) < vol.size, trial
        want = cv.score_covariance(leaves, w, 0.1)
        got, ok = cv.volume_covariance(vol, idx, threshold, 200_000, w, 0.1)
        assert ok
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-15)
        # over the cap: the whole window's ("don't know") covariance, flagged incomplete
        capped, ok = cv.volume_covariance(vol, idx, threshold, len(leaves) - 1, w, 0.1)
        assert not ok
        np.testing.assert_array_equal(capped, cv.uniform_covariance(w))
