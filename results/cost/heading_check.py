"""How often the heading proposals (gridodom.headings) hold a keyframe log's true turn: the share of consecutive
pairs whose reference turn lies within 10 deg (modulo 180) of one of the best k proposals, and their cost.
Reference poses are read only to score. python results/cost/heading_check.py intel [aces ...]
"""
import sys
import time

import numpy as np

from gridodom import se2
from gridodom.headings import heading_proposals
from gridodom.io import load_dataset

for name in sys.argv[1:]:
    ds = load_dataset(f"data/carmen/{name}")
    s = ds.load(ds.names("test")[0])
    turn = se2.relative_steps(s.poses)[:, 2:3]
    t0 = time.perf_counter()
    p = heading_proposals(s.ranges[:-1], s.angles[:-1], s.ranges[1:], s.angles[1:], 3)
    ms = (time.perf_counter() - t0) / len(turn) * 1e3
    off = np.abs(np.degrees(se2.wrap_angle(2 * (turn - p))) / 2)  # modulo 180 deg
    hits = ", ".join(f"top {k} {np.mean(np.nanmin(off[:, :k], 1) < 10):.3f}" for k in (1, 2, 3))
    print(f"{name}: {len(turn)} pairs, turn within 10 deg of the proposals: {hits}; {ms:.3f} ms/pair; largest turn "
          f"{np.degrees(np.abs(turn)).max():.0f} deg; pairs without a proposal {np.isnan(p[:, 0]).mean():.3f}")
