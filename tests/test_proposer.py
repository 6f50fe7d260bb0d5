"""A proposer network: a cheaper checkpoint runs a pair's first passes (and a keyframe match's), this one the rest."""

import numpy as np
import pytest
import torch

from baselines.hybrid import hybrid_from_checkpoint
from gridodom import checkpoint, se2
from gridodom.checkpoint import load_checkpoint, release_checkpoint, save_checkpoint
from gridodom.cli import run_main
from gridodom.commands.export import main as export_main
from gridodom.encoders import GridEncoder
from gridodom.errors import CheckpointError, ValidationError
from gridodom.models import get_model
from gridodom.odometer import NetworkEstimator, Odometer
from gridodom.scan import Scan
from gridodom.search import SearchOptions
from gridodom.speed import count_passes
from tests.synthetic import make_sequence
from tests.test_odometer import tiny_checkpoint


def _small_checkpoint(path):
    """Another network than ``tiny_checkpoint``'s: other weights, coarser grids (32 cells)."""
    torch.manual_seed(3)
    args = {"channels": [4, 8], "head_hidden": [8], "input_shape": [2, 32, 32]}
    model = get_model("gridnet", **args)
    return save_checkpoint(path, {"model": {"name": "gridnet", "plugin": "", "args": args},
                                  "encoder": GridEncoder(32, 15.0, 0.2).to_dict(), "state_dict": model.state_dict(),
                                  "scaling": {"mean": [0.1, 0.0, 0.0], "std": [0.2, 0.1, 0.1]},
                                  "calibration": {"cov_scale": 1.0, "cov_const": None}})


@pytest.fixture(scope="module")
def nets(tmp_path_factory):
    d = tmp_path_factory.mktemp("proposer")
    return tiny_checkpoint(d / "main.pt"), _small_checkpoint(d / "small.pt")


def test_the_proposers_passes_come_first_and_are_counted_apart(nets):
    main, small = nets
    seq = make_sequence(n=8, beams=180, seed=4)
    prev, cur = np.arange(7), np.arange(1, 8)
    r0, a0, r1, a1 = seq.ranges[prev], seq.angles[prev], seq.ranges[cur], seq.angles[cur]
    est = NetworkEstimator.from_checkpoint(main, passes=1, proposer=str(small), proposer_passes=2)
    seen = count_passes(est)
    got = est.estimate(seq, prev, cur)
    assert (seen["rows"], seen["proposer_rows"]) == (7, 14)
    # by hand: the small network's two passes from zero motion, then one of the main network from there
    proposed = NetworkEstimator.from_checkpoint(small, passes=2).estimate_pairs(r0, a0, r1, a1).poses
    want = NetworkEstimator.from_checkpoint(main).refine_pairs(r0, a0, r1, a1, proposed, 1)
    np.testing.assert_allclose(got.poses, want[0], atol=1e-9)
    np.testing.assert_allclose(got.cov, want[1], rtol=1e-9, atol=1e-15)
    plain = NetworkEstimator.from_checkpoint(main, passes=1).estimate(seq, prev, cur)
    assert not np.allclose(plain.poses, got.poses, atol=1e-6)
    # no passes asked of it: the proposer is not loaded, and the answer is the plain one
    idle = NetworkEstimator.from_checkpoint(main, passes=1, proposer=str(small))
    assert idle.proposer_network() is None
    np.testing.assert_array_equal(idle.estimate(seq, prev, cur).poses, plain.poses)


def test_a_search_screens_the_proposers_answers_from_every_start(nets):
    main, small = nets
    seq = make_sequence(n=8, beams=180, seed=4)
    prev, cur = np.arange(7), np.arange(1, 8)
    r0, a0, r1, a1 = seq.ranges[prev], seq.angles[prev], seq.ranges[cur], seq.angles[cur]
    starts = [(0, 0, 0), (0.3, 0, 0), (0.0, 0.0, 0.6)]
    kw = {"passes": 1, "check_passes": 1, "starts": starts, "proposer": str(small), "proposer_passes": 2}
    est = NetworkEstimator.from_checkpoint(main, **kw)
    seen = count_passes(est)
    got = est.estimate(seq, prev, cur)
    # 2 proposer passes from each of 3 starts; then every answer 1 pass and 1 backward pass of this network
    assert (seen["proposer_rows"], seen["rows"]) == (7 * 3 * 2, 7 * 3 * 2)
    # by hand: the proposer's answers from each start, this network's candidate from each, the lowest score
    small_est = NetworkEstimator.from_checkpoint(small)
    found = [est._candidate(r0, a0, r1, a1, small_est.refine_pairs(r0, a0, r1, a1, np.tile(s, (7, 1)), 2)[0])
             for s in starts]
    best = np.argmin(np.stack([f[2] for f in found]), axis=0)
    np.testing.assert_allclose(got.poses, np.stack([f[0] for f in found])[best, np.arange(7)], atol=1e-5)
    # the screen keeps 1 start after the proposer's passes, the check runs on the proposer: this network runs 1 pass
    lean = NetworkEstimator.from_checkpoint(main, **kw, screen_keep=1, proposer_checks=True)
    seen = count_passes(lean)
    lean.estimate(seq, prev, cur)
    assert (seen["rows"], seen["proposer_rows"]) == (7, 7 * 3 * 2 + 7)
    # proposer_checks without a proposer's search is refused with its name
    with pytest.raises(ValidationError, match="proposer_checks"):
        SearchOptions(proposer_checks=True, proposer="x", proposer_passes=1)


def test_the_screen_keeps_answers_from_distinct_basins():
    from gridodom.odometer import _distinct_best
    poses = np.array([[[0, 0, 0]], [[0.05, 0, 0]], [[1, 0, 0]], [[1.02, 0, 0.01]]], float)  # two basins, 2 each
    score = np.array([[1.0], [2.0], [3.0], [0.5]])
    assert _distinct_best(poses, score, 2).ravel().tolist() == [3, 0]  # the best of each basin, not the two best
    assert _distinct_best(poses, score, 3).ravel().tolist() == [3, 0, 1]  # then the next lowest of the rest


def test_keyframe_matches_start_with_the_proposer_in_batches_and_in_the_odometer(nets):
    main, small = nets
    seq = make_sequence(n=14, beams=180, seed=5)
    prev, cur = np.arange(13), np.arange(1, 14)

    def est(**kw):
        return NetworkEstimator.from_checkpoint(main, passes=1, keyframe_m=0.5, keyframe_passes=1, proposer=str(small),
                                                proposer_passes=1, **kw)
    whole = est(proposer_keyframe_passes=2)
    seen = count_passes(whole)
    batch = whole.estimate(seq, prev, cur)
    # the pairs' passes (13 pairs x 1) and each keyframe match's two: more than the pairs' alone
    assert seen["proposer_rows"] > 13 and not np.allclose(batch.poses, est().estimate(seq, prev, cur).poses, atol=1e-6)
    odo = Odometer(est(proposer_keyframe_passes=2), threads=1)
    for r, a in zip(seq.ranges, seq.angles):
        pose, _ = odo.step(Scan(r, a))
    np.testing.assert_allclose(pose, se2.accumulate(np.zeros(3), batch.poses)[-1], atol=1e-9)


def test_a_proposer_adapted_with_the_network_runs_where_the_shipped_one_is_named(nets, tmp_path):
    """A checkpoint's ``proposers`` record (``gridodom adapt``): where a search names the shipped coarse network as
    its proposer, the file beside the checkpoint runs instead, whatever the search (its record, a preset)."""
    main, small = nets
    folder = tmp_path / "adapted"
    folder.mkdir()
    release_checkpoint(small, folder / "proposer.pt")
    release_checkpoint(main, folder / "best.pt", proposers={"pretrained-coarse": "proposer.pt"})
    est = NetworkEstimator.from_checkpoint(folder, passes=1, proposer="pretrained-coarse", proposer_passes=2)
    assert est.search.proposer == str(folder / "proposer.pt")
    seq = make_sequence(n=6, beams=180, seed=4)
    prev, cur = np.arange(5), np.arange(1, 6)
    want = NetworkEstimator.from_checkpoint(main, passes=1, proposer=str(small), proposer_passes=2)
    np.testing.assert_allclose(est.estimate(seq, prev, cur).poses, want.estimate(seq, prev, cur).poses, atol=1e-12)
    other = NetworkEstimator.from_checkpoint(folder, passes=1, proposer=str(main), proposer_passes=1)
    assert other.search.proposer == str(main)  # a proposer named otherwise runs as named
    for bad in ({"pretrained-coarse": "../proposer.pt"}, {"pretrained-coarse": "/tmp/x.pt"}, ["proposer.pt"]):
        odd = dict(load_checkpoint(folder / "best.pt"), proposers=bad)
        save_checkpoint(tmp_path / "odd.pt", {k: v for k, v in odd.items() if k not in ("path", "format", "version")})
        with pytest.raises(CheckpointError, match="proposers record"):
            load_checkpoint(tmp_path / "odd.pt")


def test_a_bad_proposer_is_refused_with_its_name(nets, tmp_path):
    main, small = nets
    with pytest.raises(ValidationError, match="need proposer"):
        SearchOptions(proposer_passes=2)
    with pytest.raises(ValidationError, match="proposer_passes and proposer_keyframe_passes must be >= 0"):
        SearchOptions(proposer=str(small), proposer_keyframe_passes=-1)
    with pytest.raises(ValidationError, match="proposer must be a checkpoint"):
        SearchOptions(proposer="  ", proposer_passes=1)
    with pytest.raises(CheckpointError, match="proposer: .*no-such"):
        NetworkEstimator.from_checkpoint(main, proposer=str(tmp_path / "no-such.pt"), proposer_passes=1)
    bad = tmp_path / "not-a-checkpoint.pt"
    bad.write_bytes(b"not a checkpoint")
    est = NetworkEstimator.from_checkpoint(main, proposer=str(bad), proposer_passes=1)
    with pytest.raises(CheckpointError, match="proposer"):
        est.estimate(make_sequence(n=3, beams=180, seed=1), np.array([0]), np.array([1]))


def test_a_release_records_the_proposer_and_the_hybrid_runs_its_passes_itself(nets, tmp_path):
    main, small = nets
    out = tmp_path / "rel.pt"
    assert export_main(["--checkpoint", str(main), "--release", str(out), "--passes", "1", "--keyframe-m", "1.0",
                        "--keyframe-passes", "1", "--proposer", str(small), "--proposer-passes", "2",
                        "--proposer-keyframe-passes", "2"]) == 0
    # a proposer that cannot be found is refused before anything is written
    gone = tmp_path / "gone.pt"
    assert run_main(export_main, ["--checkpoint", str(main), "--release", str(gone), "--passes", "1", "--proposer",
                                  str(tmp_path / "no-such.pt"), "--proposer-passes", "2"]) == 2
    assert not gone.exists()
    rec = load_checkpoint(out)["inference"]
    assert (rec["proposer"], rec["proposer_passes"], rec["proposer_keyframe_passes"]) == (str(small), 2, 2)
    est = NetworkEstimator.from_checkpoint(out)
    assert est.proposer_network().encoder.spec.size_cells == 32
    hyb = hybrid_from_checkpoint(out, csm_config="")
    assert hyb.network.passes == 3 and not hyb.network.search.proposes  # 1 + the proposer's 2, its own
    asked = hybrid_from_checkpoint(out, csm_config="", passes=2, proposer_passes=1)
    assert asked.network.passes == 2 and asked.network.proposer_passes == 1
    # an older file, without the fields, still loads and runs as it did
    old = release_checkpoint(main, tmp_path / "old.pt", {"passes": 3})
    assert not NetworkEstimator.from_checkpoint(old).search.proposes


def test_the_shipped_network_runs_the_shipped_coarse_one_first():
    est = NetworkEstimator.from_checkpoint(checkpoint.PRETRAINED)
    proposer = est.proposer_network()
    assert proposer is not None and est.search.proposer == checkpoint.PRETRAINED_COARSE
    assert proposer.encoder.spec.size_cells < est.encoder.spec.size_cells
    assert est.proposer_passes >= 1 and est.proposer_keyframe_passes >= 1
