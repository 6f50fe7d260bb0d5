"""The small_gicp and KISS-ICP peer adapters recover known motion on synthetic scans."""

import numpy as np
import pytest

from baselines.methods import kiss_icp, small_gicp
from baselines.peers.icp import to_se2, to_se3
from gridodom import se2
from tests.synthetic import make_sequence


def test_se2_se3_round_trip():
    p = np.array([1.5, -0.3, 2.9])
    np.testing.assert_allclose(to_se2(to_se3(p)), p)
    np.testing.assert_allclose(to_se3(se2.compose(p, p)), to_se3(p) @ to_se3(p), atol=1e-12)


@pytest.mark.parametrize("kind", ["ICP", "GICP"])
def test_small_gicp_recovers_the_motion_of_a_pair(kind):
    pytest.importorskip("small_gicp", reason="small-gicp is the 'peers' extra")
    seq = make_sequence(n=6, beams=360, seed=2, step_m=0.1, turn_deg=3.0)
    est = small_gicp(registration_type=kind, downsampling_resolution_m=0.05, max_correspondence_distance_m=0.5)
    prev, cur = np.arange(5), np.arange(1, 6)
    out = est.estimate(seq, prev, cur)
    err = se2.relative(se2.relative(seq.poses[prev], seq.poses[cur]), out.poses)
    assert out.ok.all()
    # point-to-point ICP pairs different samples of the same walls: a few cm of bias on a noise-free room
    assert np.abs(err[:, :2]).max() < (0.04 if kind == "ICP" else 0.02)
    assert np.degrees(np.abs(err[:, 2])).max() < (1.5 if kind == "ICP" else 0.5)  # of 3 deg per step: a sign or
    assert np.all(np.linalg.eigvalsh(out.cov) > 0)  # source/target mix-up would err by 6 deg  # from the inverse Hessian


def test_kiss_icp_chains_a_sequence_and_restarts_on_a_new_one():
    pytest.importorskip("kiss_icp", reason="kiss-icp is the 'peers' extra")
    seq = make_sequence(n=15, beams=360, seed=3, step_m=0.1, turn_deg=2.0)
    est = kiss_icp(voxel_size_m=0.1)
    prev, cur = np.arange(14), np.arange(1, 15)
    first = est.estimate(seq, prev, cur).poses
    err = se2.relative(se2.relative(seq.poses[prev], seq.poses[cur]), first)
    assert np.abs(err[:, :2]).max() < 0.05 and np.degrees(np.abs(err[:, 2])).max() < 1.0
    again = est.estimate(seq, prev[:5], cur[:5]).poses  # back to the start: a fresh pipeline
    np.testing.assert_allclose(again, first[:5], atol=1e-9)
