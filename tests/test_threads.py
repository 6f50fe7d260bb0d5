"""Thread counts: torch and numba set together; the tuner follows a neighbour that starts and stops."""

import numba
import numpy as np
import torch

from gridodom.encoders import GridEncoder
from gridodom.speed import room_scans
from gridodom.threads import ThreadTuner, set_cpu_threads


def test_torch_keeps_its_thread_count_after_a_numba_parallel_kernel():
    before = torch.get_num_threads(), numba.get_num_threads()
    try:
        set_cpu_threads(1)
        r, a = room_scans(3)
        GridEncoder().encode(r[:-1], a[:-1], r[1:], a[1:])  # numba parallel rasterisation
        assert torch.get_num_threads() == 1 and numba.get_num_threads() == 1
    finally:
        torch.set_num_threads(before[0])
        numba.set_num_threads(before[1])


def _run(tuner, seconds_of, steps):
    """Drive the tuner with a step time that depends on the thread count and the step; thread counts used."""
    used = []
    for k in range(steps):
        n = tuner.begin()
        used.append(n)
        tuner.end(seconds_of(n, k))
    return np.array(used)


def test_the_tuner_moves_to_one_thread_soon_after_a_neighbour_starts_and_back_after_it_stops():
    busy = range(100, 400)

    def seconds(n, k):  # idle: 2 threads twice as fast; busy: 2 threads spin, 6x slower than 1
        if k in busy:
            return {1: 0.27, 2: 1.7}[n]
        return {1: 0.27, 2: 0.15}[n]

    tuner = ThreadTuner(2, period=200, probe=4, window=8, slow_factor=1.5, setter=lambda n: None, settle=25)
    used = _run(tuner, seconds, 700)
    assert used[8:33].tolist() == [2] * 25  # the first probe (8 steps) found 2 threads faster
    assert used[33:41].tolist() == [1] * 4 + [2] * 4 and used[41:100].tolist() == [2] * 59  # the settling probe
    first_one = 100 + int(np.argmax(used[100:] == 1))
    assert first_one < 100 + 8  # half a window of slow steps moves the median, then the probe starts with 1
    # in the busy phase 2 threads run only in the steps before the switch and in the probes' 2-thread steps
    assert np.sum(used[100:400] == 2) <= 4 + 4 + 4
    cost = np.mean([seconds(n, k) for k, n in zip(range(100, 400), used[100:400])])
    assert cost < 1.5 * 0.27  # the goal: at most ~2x the idle 1-thread step
    assert np.mean(used[600:] == 2) > 0.9  # the periodic probe after the neighbour left went back to 2
    assert tuner.probes >= 3


def test_one_core_means_no_probing():
    tuner = ThreadTuner(1, setter=lambda n: None)
    assert _run(tuner, lambda n, k: 0.1, 50).tolist() == [1] * 50 and tuner.probes == 0


def test_a_first_probe_misled_by_the_first_steps_is_corrected_soon():
    """The run's first steps are slow whatever the count; the 2-thread ones happened to be timed there."""
    def seconds(n, k):
        return 1.0 if k < 8 and n == 2 else {1: 0.27, 2: 0.15}[n]

    tuner = ThreadTuner(2, period=300, setter=lambda n: None, settle=25)
    used = _run(tuner, seconds, 120)
    assert used[8:33].tolist() == [1] * 25  # misled: one thread
    assert used[41:].tolist() == [2] * (120 - 41)  # the settling probe put it right, long before period
    assert tuner.probes == 2
