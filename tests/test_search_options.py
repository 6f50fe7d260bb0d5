"""The network's search options as one record: defaults, round trips, refused input, and the estimator built from it."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from gridodom.checkpoint import load_checkpoint, release_checkpoint
from gridodom.errors import CheckpointError, ConfigError, ValidationError
from gridodom.odometer import NetworkEstimator, model_from_checkpoint
from gridodom.presets import HYBRID_PRESETS, KEYFRAME_SEARCH, NETWORK_PRESETS, network_preset
from gridodom.search import SEARCH_AGREE_WEIGHT, SEARCH_FIELDS, SearchOptions
from tests.synthetic import make_sequence
from tests.test_odometer import STD, tiny_checkpoint


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory):
    return tiny_checkpoint(tmp_path_factory.mktemp("ckpt") / "tiny.pt")


def test_defaults_are_one_pass_from_zero_motion():
    assert SearchOptions().to_dict() == {
        "passes": 1, "symmetric": False, "starts": None, "check_passes": 2, "agree_weight": 50.0,
        "motion_start": False, "motion_weight": 0.0, "screen_keep": 0, "screen_passes": 2, "heading_proposals": 0,
        "keyframe_m": 0.0, "keyframe_deg": 30.0, "keyframe_passes": 2, "keyframe_fuse": 0.0, "keyframe_smooth": False,
        "warp_anchor_m": 0.0, "warp_anchor_deg": 10.0, "proposer": None, "proposer_passes": 0,
        "proposer_keyframe_passes": 0, "proposer_checks": False}
    assert SEARCH_AGREE_WEIGHT == 50.0 and SEARCH_FIELDS == tuple(SearchOptions().to_dict())


def test_round_trip_through_a_dict_and_json():
    search = SearchOptions.from_dict(KEYFRAME_SEARCH)
    # starts in degrees in the preset's table, radians in the record: (0.7, 0, -35 deg) is the third
    assert len(search.starts) == 10 and search.starts[2] == (0.7, 0.0, math.radians(-35.0))
    assert all(type(v) is float for s in search.starts for v in s)
    doc = json.loads(json.dumps(search.to_dict()))
    assert SearchOptions.from_dict(doc) == search and hash(SearchOptions.from_dict(doc)) == hash(search)
    assert SearchOptions.from_dict(None) == SearchOptions.from_dict({}) == SearchOptions()
    # starts as an array, a list of lists or one triple: the same tuple of triples
    assert SearchOptions(starts=np.array([[0.5, 0, 0]])).starts == SearchOptions(starts=(0.5, 0.0, 0.0)).starts \
        == ((0.5, 0.0, 0.0),)
    # counts and flags are normalised: a YAML 4.0 is 4 passes
    assert SearchOptions(passes=4.0, symmetric=np.bool_(True)) == SearchOptions(passes=4, symmetric=True)


def test_replace_checks_again():
    base = SearchOptions(passes=4)
    assert base.replace(passes=2).passes == 2 and base.passes == 4  # a copy: the record is frozen
    with pytest.raises(AttributeError):
        base.passes = 2
    with pytest.raises(ValidationError, match="passes must be >= 1, got 0"):
        base.replace(passes=0)


def test_an_unknown_key_is_named_with_the_known_ones():
    with pytest.raises(ConfigError, match=r"unknown search option 'pases'; known: passes, symmetric, starts"):
        SearchOptions.from_dict({"pases": 3})
    with pytest.raises(ConfigError, match=r"'keyframes', 'x'"):
        SearchOptions.from_dict({"passes": 2, "keyframes": 1, "x": 0})
    with pytest.raises(ConfigError, match="unknown search option 'pases'"):
        SearchOptions().replace(pases=3)
    with pytest.raises(ConfigError, match="mapping"):
        SearchOptions.from_dict([("passes", 2)])


@pytest.mark.parametrize("fields, message", [
    ({"passes": 0}, "passes must be >= 1, got 0"),
    ({"passes": 2.5}, "passes must be a whole number, got 2.5"),
    ({"passes": float("nan")}, "passes must be a whole number"),
    ({"check_passes": 0}, "check_passes must be >= 1"),
    ({"agree_weight": -1.0}, "agree_weight must be finite and >= 0, got -1.0"),
    ({"agree_weight": float("inf")}, "agree_weight must be finite"),
    ({"agree_weight": "50"}, "agree_weight must be a number"),
    ({"motion_weight": -1.0, "motion_start": True}, "motion_weight must be finite and >= 0"),
    ({"motion_weight": 5.0}, "motion_weight .* needs motion_start"),
    ({"screen_keep": -1}, "screen_keep must be >= 0"),
    ({"screen_keep": 1, "passes": 2, "screen_passes": 2}, r"screen_passes must be >= 1 and < passes \(2\), got 2"),
    ({"screen_passes": 0}, "screen_passes must be >= 1"),
    ({"heading_proposals": -1, "starts": [(0, 0, 0)]}, "heading_proposals must be >= 0"),
    ({"heading_proposals": 2}, "heading_proposals .* needs starts"),
    ({"keyframe_m": -1.0}, "keyframe_m must be finite and >= 0"),
    ({"keyframe_m": float("nan")}, "keyframe_m must be finite"),
    ({"keyframe_deg": 0.0}, "keyframe_deg finite and > 0"),
    ({"keyframe_passes": 0}, "keyframe_passes must be >= 1"),
    ({"keyframe_fuse": float("nan")}, "keyframe_fuse must be finite and >= 0"),
    ({"keyframe_smooth": True}, "keyframe_smooth .* needs keyframe_fuse > 0"),
    ({"symmetric": "false"}, "symmetric must be true or false, got 'false'"),
    ({"starts": [(0.0, np.nan, 0.0)]}, "starts: need at least one finite"),
    ({"starts": [(0.0, 1.0)]}, r"starts: need \(dx, dy, dtheta\) triples"),
    ({"starts": []}, "starts: need at least one"),
])
def test_bad_values_name_their_field(fields, message):
    with pytest.raises(ValidationError, match=message):
        SearchOptions.from_dict(fields)


def test_every_preset_is_a_valid_search():
    searches = {name: SearchOptions.from_dict(network_preset(name)) for name in NETWORK_PRESETS}
    assert searches["stream"] == SearchOptions()
    assert searches["keyframe-search"].screen_keep == 3 and searches["keyframe-search"].motion_start
    for kw in HYBRID_PRESETS.values():  # a hybrid preset's search part
        SearchOptions.from_dict({k: v for k, v in kw.items() if k in SEARCH_FIELDS})


def _pairs(n=4):
    seq = make_sequence(n=n + 1, beams=90, seed=2)
    return seq.ranges[:-1], seq.angles[:-1], seq.ranges[1:], seq.angles[1:]


SEARCH = {"passes": 3, "starts": [(0, 0, 0), (0.3, 0, math.radians(20.0))], "check_passes": 1, "screen_keep": 1,
          "screen_passes": 1, "symmetric": True, "agree_weight": 10.0}


def test_an_estimator_from_a_record_equals_one_from_keywords(ckpt):
    model, encoder = model_from_checkpoint(load_checkpoint(ckpt))
    direct = NetworkEstimator(model.eval(), encoder, [0.05, 0.0, 0.0], STD, cov_scale=2.0,
                              search=SearchOptions.from_dict(SEARCH))
    loaded = NetworkEstimator.from_checkpoint(ckpt, **SEARCH)
    assert direct.search == loaded.search and loaded.passes == 3 and len(loaded.starts) == 2
    assert all(getattr(loaded, f) == getattr(loaded.search, f) for f in SEARCH_FIELDS)  # the fields read as before
    a, b = direct.estimate_pairs(*_pairs()), loaded.estimate_pairs(*_pairs())
    assert np.array_equal(a.poses, b.poses) and np.array_equal(a.cov, b.cov)  # to the bit
    with pytest.raises(AttributeError, match=r"est.search = est.search.replace\(passes=...\)"):
        loaded.passes = 1  # an attribute set would leave the search behind it unchanged
    with pytest.raises(ValidationError, match="search must be a SearchOptions"):
        NetworkEstimator(model, encoder, [0, 0, 0], STD, search=SEARCH)


def test_from_checkpoint_takes_the_record_then_search_then_fields(ckpt, tmp_path):
    rel = release_checkpoint(ckpt, tmp_path / "rel.pt", SearchOptions(passes=3, symmetric=True).to_dict())
    assert NetworkEstimator.from_checkpoint(rel).search == SearchOptions(passes=3, symmetric=True)
    assert NetworkEstimator.from_checkpoint(rel, search=SearchOptions()).search == SearchOptions()
    assert NetworkEstimator.from_checkpoint(rel, search=SearchOptions(symmetric=True), passes=2).search == \
        SearchOptions(passes=2, symmetric=True)
    assert NetworkEstimator.from_checkpoint(rel, keyframe_m=1.0).search == \
        SearchOptions(passes=3, symmetric=True, keyframe_m=1.0)
    with pytest.raises(ConfigError, match="unknown search option 'pases'"):
        NetworkEstimator.from_checkpoint(rel, pases=2)
    with pytest.raises(ValidationError, match="keyframe_passes"):
        NetworkEstimator.from_checkpoint(rel, keyframe_passes=0)


def test_a_record_this_version_cannot_run_is_refused(ckpt, tmp_path):
    odd = release_checkpoint(ckpt, tmp_path / "odd.pt", {"passes": 2, "beam_search": 4})
    with pytest.raises(CheckpointError, match=r"odd.pt: inference record: unknown search option 'beam_search'"):
        NetworkEstimator.from_checkpoint(odd)
    bad = release_checkpoint(ckpt, tmp_path / "bad.pt", {"passes": -1})
    with pytest.raises(CheckpointError, match=r"bad.pt: inference record: passes must be >= 1, got -1"):
        NetworkEstimator.from_checkpoint(bad, passes=2)  # the file is bad whatever the keywords say


@pytest.mark.slow
def test_the_record_and_the_presets_load_without_torch():
    code = "import sys, gridodom.search, gridodom.presets; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
