"""Timing a benchmark's rows taking turns: on a fake clock, so that what is asserted is the bookkeeping."""

import numpy as np
import pytest

from gridodom.commands.compare import CompareConfig, compare, timing
from gridodom.config import from_dict
from gridodom.errors import ConfigError
from gridodom.evaluation import Estimates
from gridodom.io import write_dataset
from tests.synthetic import make_sequence


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


class Fake:
    """Costs ``ms`` a pair on the fake clock (``first_ms`` a pair on its first call); records the calls."""

    def __init__(self, name, clock, ms, first_ms=None, log=None, fail=False):
        self.name, self.clock, self.ms, self.first_ms, self.log, self.fail = name, clock, ms, first_ms, log, fail
        self.calls = 0

    def estimate(self, seq, prev, cur):
        if self.fail:
            raise RuntimeError("broken on purpose")
        ms = self.first_ms if self.calls == 0 and self.first_ms is not None else self.ms
        self.calls += 1
        self.clock.now += 1e-3 * ms * len(prev)
        if self.log is not None:
            self.log.append((self.name, len(prev), int(prev[0])))
        return Estimates(np.zeros((len(prev), 3)), None, np.ones(len(prev), bool))


@pytest.fixture
def clock(monkeypatch):
    c = Clock()
    monkeypatch.setattr(timing.time, "perf_counter", c)
    return c


def test_turn_pairs_are_a_block_unless_that_takes_too_long():
    assert timing.turn_pairs(2.0, 3.0, 10_000) == timing.MAX_PAIRS
    assert timing.turn_pairs(20.0, 3.0, 10_000) == 150
    assert timing.turn_pairs(5_000.0, 3.0, 10_000) == timing.MIN_PAIRS
    assert timing.turn_pairs(None, 3.0, 10_000) == timing.MIN_PAIRS
    assert timing.turn_pairs(float("nan"), 3.0, 10_000) == timing.MIN_PAIRS
    assert timing.turn_pairs(2.0, 3.0, 30) == 30  # a short sequence


def test_blocks_are_spread_over_the_sequences_laid_end_to_end():
    m = timing.MAX_PAIRS
    assert timing.block_starts([3000], 3) == [(0, 500 - m // 2), (0, 1500 - m // 2), (0, 2500 - m // 2)]
    # four sequences of 500 pairs: centres at 250, 750, 1250, 1750 of 2000 -> one block in each, centred
    assert timing.block_starts([500] * 4, 4) == [(q, 250 - m // 2) for q in range(4)]
    # a sequence shorter than a block: its start
    assert timing.block_starts([100, 100], 2) == [(0, 0), (1, 0)]
    # a centre near a sequence's end: the block kept inside it (centre 150 of a 200-pair one)
    assert timing.block_starts([200, 200], 4)[1] == (0, 0)
    assert timing.block_starts([1000, 300], 2)[1] == (0, 1000 - m)  # centre 975: the block ends at 1000
    assert timing.block_starts([300, 2000], 2) == [(1, 275 - m // 2), (1, 1425 - m // 2)]  # both in the long one


def test_rows_take_turns_in_a_rotating_order_and_the_warm_up_does_not_count(clock):
    seqs = [make_sequence(60, beams=30, seed=0, name="s")]
    log = []
    rows = [("a", Fake("a", clock, 2.0, first_ms=500.0, log=log), 2.0, None),
            ("b", Fake("b", clock, 8.0, log=log), 8.0, None),
            ("c", Fake("c", clock, 1.0, log=log), 1.0, 10)]
    got = timing.time_in_turns(rows, seqs, 1, rounds=3, max_turn_s=0.2, progress=False)
    assert got["a"]["ms_per_pair"] == pytest.approx(2.0)  # its slow first call was the warm-up round
    assert got["b"]["ms_per_pair"] == pytest.approx(8.0)
    assert got["c"]["ms_per_pair"] == pytest.approx(1.0)
    assert all(g["rounds"] == 3 for g in got.values())
    # the warm-up: a few pairs; then the block (the 59 pairs), b only those it estimates in 0.2 s, c its 10 steps
    assert [(name, n) for name, n, _ in log[:3]] == [("a", 16), ("b", 16), ("c", 10)]
    assert {name: n for name, n, _ in log[3:6]} == {"a": 59, "b": 25, "c": 10}
    assert all(start == 0 for _, _, start in log)  # 59 pairs, fewer than a block: every round from the start
    order = [name for name, _, _ in log]
    assert order == ["a", "b", "c", "b", "c", "a", "c", "a", "b", "a", "b", "c"]


def test_every_row_estimates_the_same_blocks_in_every_sequence(clock):
    seqs = [make_sequence(400, beams=30, seed=2, name="one"), make_sequence(600, beams=30, seed=3, name="two")]
    log = []

    class Logged(Fake):
        def estimate(self, seq, prev, cur):
            log.append((self.name, seq.name, int(prev[0]), len(prev)))
            return super().estimate(seq, prev, cur)

    rows = [("a", Logged("a", clock, 1.0), 1.0, None), ("b", Logged("b", clock, 1.0), 1.0, 100)]
    got = timing.time_in_turns(rows, seqs, 1, rounds=2, max_turn_s=10.0, progress=False)
    blocks = timing.block_starts([399, 599], 2)
    a = [(s, p) for name, s, p, _ in log if name == "a"]
    assert a == [("one", 0)] + [(seqs[q].name, first) for q, first in blocks]
    assert {s for name, s, _, _ in log if name == "b"} == {"one", "two"}
    assert all(p + n <= 100 for name, _, p, n in log if name == "b")  # its first 100 steps a sequence
    assert got["a"]["pairs"] == timing.MAX_PAIRS and got["b"]["pairs"] == 100


def test_a_row_whose_turn_fails_keeps_no_figure_and_the_others_go_on(clock):
    seq = make_sequence(20, beams=30, seed=1, name="s")
    rows = [("ok", Fake("ok", clock, 3.0), 3.0, None), ("bad", Fake("bad", clock, 1.0, fail=True), 1.0, None)]
    got = timing.time_in_turns(rows, [seq], 1, rounds=2, max_turn_s=0.1, progress=False)
    assert set(got) == {"ok"} and got["ok"]["ms_per_pair"] == pytest.approx(3.0)


def test_compare_replaces_ms_per_pair_by_the_turns_and_keeps_the_run_time(tmp_path):
    write_dataset(tmp_path / "ds", [(make_sequence(30, beams=90, seed=k, name=f"t{k}"), "test") for k in range(2)])
    spec = {"out": str(tmp_path / "results"), "runs": str(tmp_path / "runs"), "plots": False,
            "benchmarks": [{"name": "tiny", "data": str(tmp_path / "ds")}],
            "methods": [{"name": "zero-motion", "factory": "zero_motion"},
                        {"name": "csm", "factory": "csm", "args": {"config": "configs/csm.yaml"}},
                        {"name": "csm-sigma-auto", "factory": "csm_sigma_auto",
                         "args": {"config": "configs/csm.yaml", "name": "csm-sigma-auto"}}],
            "skip_study": {"benchmarks": []}, "timing_rounds": 2, "timing_max_turn_s": 0.05}
    res = compare(from_dict(CompareConfig, spec), allow_train=False)
    rows = {r["method"]: r for r in res["tiny"]}
    for r in rows.values():
        assert r["run_ms_per_pair"] > 0 and r["ms_per_pair"] > 0
        assert r["pairs_per_s"] == pytest.approx(1e3 / r["ms_per_pair"])
    # the sigma chosen per sequence on its first call: a turn would not repeat that work, so the run's time stays
    auto = rows["csm-sigma-auto"]
    assert auto["ms_per_pair"] == auto["run_ms_per_pair"]
    assert rows["csm"]["ms_per_pair"] != rows["csm"]["run_ms_per_pair"]
    assert rows["csm"]["ms_per_pair"] > rows["zero-motion"]["ms_per_pair"]
    md = (tmp_path / "results" / "tiny.md").read_text()
    assert "run ms/pair" in md and "the rows taking turns in a rotating order on the same pairs (2 blocks" in md
    assert "its run's time kept (per-sequence work a turn would not repeat): csm-sigma-auto" in md
    with pytest.raises(ConfigError, match="timing_rounds"):
        from_dict(CompareConfig, {**spec, "timing_rounds": -1})
