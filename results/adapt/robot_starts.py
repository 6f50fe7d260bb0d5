"""A next-step probe for issue #35: the keyframe search started from the robot's own steps.

The starts of the ``keyframe-search`` preset are a generic lattice. Here they are the k-means centres of the
steps `gridodom adapt` labelled on the first 70 % (from the scans and odometry alone, ``runs/adapt-<log>/labels``),
plus zero motion, and the shipped network searches the held-out 30 % with them (reference poses read only to score):
    python results/adapt/robot_starts.py intel aces
"""

import sys

import numpy as np
from scipy.cluster.vq import kmeans2

from data_tools.readers import read_input
from gridodom import se2
from gridodom.evaluation import evaluate
from gridodom.io import load_dataset
from gridodom.odometer import estimator_from_checkpoint
from gridodom.presets import KEYFRAME_SEARCH

K = 9  # starts from the labels, besides zero motion: the preset has 10 starts in all


def robot_starts(labels_root, k: int = K, seed: int = 0) -> list[tuple[float, float, float]]:
    ds = load_dataset(labels_root)
    steps = np.concatenate([se2.relative_steps(ds.load(n).poses) for n in ds.names("train")])
    scaled = steps * np.array([1.0, 1.0, 1.0 / np.radians(35.0) * 0.35])  # 35 deg weighs as 0.35 m, the lattice's
    centres, _ = kmeans2(scaled, k, seed=seed, minit="++")
    centres = centres / np.array([1.0, 1.0, 1.0 / np.radians(35.0) * 0.35])
    return [(0.0, 0.0, 0.0)] + [tuple(map(float, c)) for c in centres]


def main(names: list[str]) -> None:
    for name in names:
        (s,) = read_input(f"data/logs/{name}-corrected.log.gz")
        cut = int(np.floor(0.7 * len(s) + 1e-9))
        held = s.subset(np.arange(cut, len(s)), name=f"{name}-holdout")
        starts = robot_starts(f"runs/adapt-{name}/labels")
        print(name, "starts (m, m, deg):", [(round(x, 2), round(y, 2), round(np.degrees(t))) for x, y, t in starts])
        for label, kw in (("preset starts", KEYFRAME_SEARCH), ("robot starts", {**KEYFRAME_SEARCH, "starts": starts})):
            est = estimator_from_checkpoint("pretrained", precision="auto", **kw)
            ev = evaluate(est, [held], progress=False)
            r = ev.summary
            print(f"  {label}: fail {100 * r['fail_rate']:.1f} % ({round(r['fail_rate'] * r['steps'])} of "
                  f"{r['steps']}), seg10 {r['seg10_trans_pct']:.2f} %, {r['ms_per_pair']:.0f} ms/pair")


if __name__ == "__main__":
    main(sys.argv[1:])
