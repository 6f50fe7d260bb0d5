"""The Karto peer adapter (skips when karto-scanmatcher is not installed)."""

import dataclasses

import numpy as np
import pytest

from baselines.peers.karto import KartoConfig, uniform_beams
from gridodom import se2
from gridodom.errors import ConfigError
from gridodom.scan import Scan
from tests.synthetic import make_sequence


def test_uniform_beams_pass_through_and_binning():
    a = np.linspace(-1.0, 1.0, 5).astype(np.float32)
    r = np.array([1.0, np.nan, 3.0, 4.0, 5.0], np.float32)
    out, a0, inc = uniform_beams(Scan(r, a))
    assert a0 == pytest.approx(-1.0) and inc == pytest.approx(0.5)
    np.testing.assert_array_equal(np.isnan(out), [False, True, False, False, False])
    # uneven angles: binned to 5 bins over [-1, 1], the minimum range per bin
    a2 = np.array([-1.0, -0.45, -0.55, 0.52, 1.0], np.float32)
    r2 = np.array([1.0, 2.0, 1.5, 4.0, 5.0], np.float32)
    out2, a02, inc2 = uniform_beams(Scan(r2, a2))
    assert inc2 == pytest.approx(0.5)
    np.testing.assert_allclose(out2, [1.0, 1.5, np.nan, 4.0, 5.0])


def test_config_validation():
    with pytest.raises(ConfigError, match="resolution_m"):
        KartoConfig(resolution_m=0.0)


def test_karto_recovers_known_motion():
    pytest.importorskip("karto_scanmatcher")
    from baselines.peers.karto import karto_match

    seq = make_sequence(n=6, beams=360, fov_deg=180.0, step_m=0.1, turn_deg=3.0, seed=2)
    T = se2.relative_steps(seq.poses)
    for i in range(1, len(seq)):
        pose, cov, response = karto_match(seq.scan(i - 1), seq.scan(i))
        e = se2.relative(T[i - 1], pose)
        assert np.linalg.norm(e[:2]) < 0.03, (i, pose, T[i - 1])
        assert abs(np.degrees(e[2])) < 0.5
        assert response > 0.5
        assert cov.shape == (3, 3) and np.all(np.isfinite(cov))


def test_karto_odometry_through_evaluate():
    pytest.importorskip("karto_scanmatcher")
    from baselines.peers.karto import KartoOdometry
    from gridodom.evaluation import PairEstimator, evaluate

    seq = make_sequence(n=8, beams=180, fov_deg=180.0, seed=5)
    est = KartoOdometry(KartoConfig())
    assert isinstance(est, PairEstimator) and est.name == "karto"
    ev = evaluate(est, [seq], progress=False)
    assert ev.summary["fail_rate"] == 0.0
    assert ev.summary["rms_trans_m"] < 0.03
    # an empty scan is flagged, not raised
    r = seq.ranges.copy()
    r[3] = np.nan
    ev2 = evaluate(est, [dataclasses.replace(seq, ranges=r)], progress=False)
    assert ev2.results[0].flagged[2] and ev2.results[0].flagged[3]
