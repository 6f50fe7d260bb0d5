"""The speed benchmark's arithmetic: the CPU's peak from its flags, the network passes counted per pair."""

import numpy as np
import pytest

from gridodom.commands.bench import peak_gflops
from gridodom.odometer import NetworkEstimator
from gridodom.speed import count_passes
from tests.synthetic import make_sequence
from tests.test_odometer import tiny_checkpoint


def test_the_peak_follows_the_vector_width_and_the_cores():
    avx2 = peak_gflops({"cpu_flags": ["avx2", "fma"]}, 2)
    if not np.isfinite(avx2):
        pytest.skip("no CPU frequency in /proc/cpuinfo")
    assert peak_gflops({"cpu_flags": ["avx2", "fma", "avx512f"]}, 2) == pytest.approx(2 * avx2)
    assert peak_gflops({"cpu_flags": []}, 2) == pytest.approx(avx2 / 4)  # no FMA: 8 fp32 FLOP a cycle
    assert peak_gflops({"cpu_flags": ["avx2", "fma"]}, 1) == pytest.approx(avx2 / 2)
    # bf16: twice the lanes with AVX512-BF16, AMX's tiles far more, the fp32 rate where it is only converted
    zen = ["avx2", "fma", "avx512f", "avx512_bf16"]
    assert peak_gflops({"cpu_flags": zen}, 2, "bf16") == pytest.approx(2 * peak_gflops({"cpu_flags": zen}, 2))
    assert peak_gflops({"cpu_flags": [*zen, "amx_bf16"]}, 2, "bf16") == pytest.approx(64 * avx2)
    assert peak_gflops({"cpu_flags": ["avx2", "fma", "avx512f"]}, 2, "bf16") == pytest.approx(2 * avx2)


@pytest.mark.parametrize("passes, symmetric, per_pair", [(1, False, 1), (3, False, 3), (2, True, 4)])
def test_passes_are_counted_per_pair(tmp_path, passes, symmetric, per_pair):
    est = NetworkEstimator.from_checkpoint(tiny_checkpoint(tmp_path / "t.pt"), passes=passes, symmetric=symmetric)
    seen = count_passes(est)
    seq = make_sequence(n=6, beams=90, seed=1)
    est.estimate(seq, np.arange(5), np.arange(1, 6))
    assert seen["rows"] == 5 * per_pair


@pytest.mark.slow
def test_the_regimes_report_the_shipped_keyframe_hybrid_beside_the_wide_matcher():
    from gridodom.commands.bench import bench_regimes

    res = bench_regimes(stream_scans=6, keyframe_scans=6)
    # the shipped network's keyframe-wide search: one pass of its own, the coarse one's screen and backward check
    assert res["keyframe_hybrid_passes_per_pair"] == 1 and res["keyframe_hybrid_proposer_passes_per_pair"] == 5
    assert res["stream_hybrid_passes_per_pair"] == 1  # at 10 Hz one pass, a window of every heading
    # the universal network's search: the coarse proposer from every start (10 + the previous step's answer,
    # 2 passes each), the network itself only on the kept answers
    assert res["keyframe_proposer_passes_per_pair"] > 20 > res["keyframe_passes_per_pair"] >= 3
    assert all(res[k] > 0 for k in ("keyframe_hybrid_ms_per_pair", "keyframe_csm_wide_ms_per_pair",
                                    "stream_hybrid_ms_per_pair", "stream_csm_ms_per_pair",
                                    "single_pass_pairs_per_s", "peak_gflops"))
