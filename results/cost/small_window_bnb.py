"""The hybrid's small window at three sizes, exhaustive against branch and bound, on every 4th pair of a log from a
start 3 cm / 2 cm / 0.6 deg off the reference step (reference poses read only to place the window).
python results/cost/small_window_bnb.py data/carmen/aces"""

import dataclasses
import sys
import time

import numpy as np

from baselines.csm.config import CSMConfig
from baselines.csm.matcher import lattice_step, match_points, scan_points
from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.config import load_config


def main(data: str) -> None:
    seq = load_sequences([data], "test")[0]
    cfg = load_config(CSMConfig, "configs/csm.yaml", []).matcher
    methods = {m: dataclasses.replace(cfg, method=m) for m in ("exhaustive", "bnb")}
    rel = se2.relative_steps(seq.poses)
    pairs = range(0, len(seq) - 1, 4)
    for lin, ang in ((0.1, 3.0), (0.2, 5.0), (0.3, 8.0)):
        spent, same, cands = dict.fromkeys(methods, 0.0), 0, 0
        for i in pairs:
            ref = scan_points(seq.scan(i), cfg, query=False)
            qry = scan_points(seq.scan(i + 1), cfg, query=True)
            size = (lin, ang, float(np.degrees(2 * lattice_step(qry, cfg))))
            found = {}
            for name, c in methods.items():
                t0 = time.perf_counter()
                found[name] = match_points(ref, qry, rel[i] + np.array([0.03, -0.02, 0.01]), c, size)
                spent[name] += time.perf_counter() - t0
            cands += found["exhaustive"].candidates
            same += found["exhaustive"].lattice_index == found["bnb"].lattice_index
        n = len(pairs)
        print(f"{data} +-{lin} m / +-{ang} deg: {cands / n:.0f} candidates; "
              + ", ".join(f"{k} {v / n * 1e3:.2f} ms" for k, v in spent.items()) + f"; same best {same} of {n}")


if __name__ == "__main__":
    main(sys.argv[1])
