"""The network's passes started at the reference pose: how far 4 passes (as the keyframe search runs) move it.

Apart from which start the search keeps, this is how well a network regresses a log's pairs. Reads the reference
poses (a diagnostic, not the product):
    python results/adapt/from_truth.py aces pretrained runs/adapt-aces
"""

import sys

import numpy as np

from data_tools.readers import read_input
from gridodom import se2
from gridodom.commands.odometry import build_method


def main(name: str, checkpoints: list[str], holdout: float = 0.3) -> None:
    (s,) = read_input(f"data/logs/{name}-corrected.log.gz")
    cut = int(np.floor((1 - holdout) * len(s) + 1e-9))
    ref = se2.relative_steps(s.poses)
    for part, ks in (("part adapted on", np.arange(0, cut - 1)), ("held out", np.arange(cut, len(s) - 1))):
        r0, a0, r1, a1 = s.ranges[ks], s.angles[ks], s.ranges[ks + 1], s.angles[ks + 1]
        for ck in checkpoints:
            est = build_method("network", ck, sparse=True)
            errs = []
            for lo in range(0, len(ks), 64):
                sl = slice(lo, lo + 64)
                p, _ = est._refined(r0[sl], a0[sl], r1[sl], a1[sl], ref[ks][sl], 4)
                errs.append(se2.relative(ref[ks][sl], p))
            e = np.concatenate(errs)
            t = np.hypot(e[:, 0], e[:, 1])
            print(f"{name} {part} ({len(ks)} pairs), {ck}: median {np.median(t):.3f} m, p90 "
                  f"{np.quantile(t, 0.9):.3f} m, > 0.2 m {100 * np.mean(t > 0.2):.1f} %")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
