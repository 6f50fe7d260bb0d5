"""Released and shipped weights: ``release_checkpoint``, ``"pretrained"`` wherever a checkpoint is taken."""

import numpy as np
import pytest

import gridodom.checkpoint as checkpoint
from gridodom.checkpoint import PRETRAINED, load_checkpoint, release_checkpoint, resolve_checkpoint
from gridodom.cli import run_main
from gridodom.commands.export import main as export_main
from gridodom.errors import CheckpointError
from gridodom.odometer import NetworkEstimator, Odometer
from gridodom.search import SearchOptions
from tests.synthetic import make_sequence
from tests.test_odometer import tiny_checkpoint


def _with_training_state(path):
    ckpt = load_checkpoint(tiny_checkpoint(path))
    ckpt["train"] = {"step": 7, "epoch": 1, "best_score": 0.5, "optimizer": {"state": {}, "big": list(range(20000))}}
    del ckpt["path"], ckpt["format"], ckpt["version"]
    return checkpoint.save_checkpoint(path, ckpt)


def test_release_drops_the_training_state_and_records_how_to_run(tmp_path):
    src = _with_training_state(tmp_path / "last.pt")
    out = release_checkpoint(src, tmp_path / "rel.pt", {"passes": 3, "symmetric": False})
    rel = load_checkpoint(out)
    assert "train" not in rel and rel["release"] == {"step": 7, "epoch": 1, "best_score": 0.5}
    assert out.stat().st_size < src.stat().st_size
    est = NetworkEstimator.from_checkpoint(out)
    assert est.passes == 3 and not est.symmetric
    assert NetworkEstimator.from_checkpoint(out, passes=1).passes == 1  # an explicit argument wins


def test_export_command_releases(tmp_path, capsys):
    src = _with_training_state(tmp_path / "last.pt")
    assert export_main(["--checkpoint", str(src), "--release", str(tmp_path / "r.pt"), "--passes", "2"]) == 0
    assert "MB" in capsys.readouterr().out and load_checkpoint(tmp_path / "r.pt")["inference"]["passes"] == 2
    # a released file released again with keyframe matches: the record says so, the release record stays
    assert export_main(["--checkpoint", str(tmp_path / "r.pt"), "--release", str(tmp_path / "k.pt"), "--passes", "3",
                        "--keyframe-m", "1.0", "--keyframe-deg", "25", "--keyframe-fuse", "4", "--keyframe-smooth"]) == 0
    rel = load_checkpoint(tmp_path / "k.pt")
    assert rel["release"] == {"step": 7, "epoch": 1, "best_score": 0.5}
    est = NetworkEstimator.from_checkpoint(tmp_path / "k.pt")
    assert (est.passes, est.keyframe_m, est.keyframe_deg, est.keyframe_passes, est.keyframe_fuse) == (3, 1.0, 25.0, 2, 4.0)
    assert est.keyframe_smooth and not NetworkEstimator.from_checkpoint(tmp_path / "r.pt").keyframe_smooth
    # the record holds every search option, so a later version's defaults do not change how the file runs
    assert rel["inference"] == SearchOptions(passes=3, keyframe_m=1.0, keyframe_deg=25.0, keyframe_fuse=4.0,
                                             keyframe_smooth=True).to_dict()
    # a bad option is refused before anything is written
    assert run_main(export_main, ["--checkpoint", str(src), "--release", str(tmp_path / "bad.pt"), "--passes", "0"]) == 2
    assert "passes must be >= 1" in capsys.readouterr().err and not (tmp_path / "bad.pt").exists()


def test_pretrained_without_shipped_weights_says_so(tmp_path, monkeypatch):
    monkeypatch.setitem(checkpoint.SHIPPED, PRETRAINED, "no-such-weights.pt")
    with pytest.raises(CheckpointError, match="no shipped weights"):
        resolve_checkpoint(PRETRAINED)
    with pytest.raises(CheckpointError, match="no shipped weights"):
        NetworkEstimator.from_pretrained()
    with pytest.raises(CheckpointError, match="no shipped weights named 'pretrained-fine'; one of pretrained, "):
        checkpoint.pretrained_path("pretrained-fine")


def test_the_shipped_coarse_proposer_loads_safely_and_screens_the_keyframe_hybrid():
    from baselines.hybrid import HybridOdometry
    from gridodom.commands.odometry import build_method
    from gridodom.presets import hybrid_preset

    path = checkpoint.pretrained_path(checkpoint.PRETRAINED_COARSE)
    assert path.stat().st_size <= 4 * 2**20 and path.parent == checkpoint.pretrained_path().parent
    ckpt = load_checkpoint(checkpoint.PRETRAINED_COARSE)  # weights only
    assert "train" not in ckpt and ckpt["encoder"]["args"]["size_cells"] < 224  # the coarse grids
    want = hybrid_preset("keyframe-wide")
    hyb = build_method("hybrid", None, sparse=True)  # the default on a keyframe log: the universal network ...
    assert isinstance(hyb, HybridOdometry) and hyb.network.encoder.spec.size_cells == 224
    proposer = hyb.network.proposer_network()  # ... behind the coarse network's screen
    assert proposer is not None and proposer.encoder.spec.size_cells == ckpt["encoder"]["args"]["size_cells"]
    assert hyb.max_window_m == want["max_window_m"] and hyb.network.heading_proposals == want["heading_proposals"] == 2
    assert hyb.network.screen_keep == 1 and hyb.fallback is not None and hyb.escalate_short_factor > 0
    assert hyb.network.passes == hyb.network.proposer_passes == 1
    # --checkpoint pretrained-coarse: the coarse network alone, as keyframe-coarse; the 10 Hz hybrid: the universal one
    coarse = build_method("hybrid", checkpoint.PRETRAINED_COARSE, sparse=True).network
    assert coarse.encoder.spec.size_cells < 224 and coarse.passes == hybrid_preset("keyframe-coarse")["passes"] == 2
    assert build_method("hybrid", None, sparse=False).network.encoder.spec.size_cells == 224
    seq = make_sequence(n=3, beams=360, seed=1, step_m=0.6, turn_deg=20.0)
    est = hyb.estimate(seq, np.array([0, 1]), np.array([1, 2]))
    assert est.ok.all() and np.all(np.isfinite(est.poses))


def test_shipped_weights_load_safely_and_run():
    """The packaged network: weights only, at most 10 MB, and it runs on a 180-beam and a 360-deg scan."""
    path = checkpoint.pretrained_path()  # part of the package: its absence is a failure
    assert path.stat().st_size <= 10 * 2**20
    ckpt = load_checkpoint(PRETRAINED)  # torch.load(weights_only=True) inside
    assert "train" not in ckpt and ckpt["encoder"]["name"] in ("grid", "grid-context")
    odo = Odometer.from_pretrained()
    for beams, fov in ((180, 180.0), (360, 360.0)):
        seq = make_sequence(n=3, beams=beams, seed=1, fov_deg=fov)
        odo.reset()
        for k in range(len(seq)):
            pose, cov = odo.step(seq.scan(k))
        assert np.all(np.isfinite(pose)) and np.all(np.isfinite(cov)) and odo.stats.lost_steps == 0
