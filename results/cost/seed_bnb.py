"""The wide matcher's coarse stage: branch and bound plain, then seeded with its own optimum (the most a seed can
save)
field, box levels and search timed apart. python results/cost/seed_bnb.py DATA PAIRS"""
# the coarse stage of the wide matcher, unseeded vs seeded with its own optimum (the best a seed can do)
import sys
import time

import numpy as np

from baselines.csm import search as S
from baselines.csm.lookup import build_likelihood_field
from baselines.csm.matcher import scan_points, window_of
from baselines.methods import _config
from gridodom.cli import load_sequences

seq = load_sequences([sys.argv[1]], "test")[0]
cfg = _config("configs/csm.yaml", (), "wide-coarse").matcher
t_plain = t_seed = t_box = t_fld = 0.0
same = 0
n = int(sys.argv[2])
for i in range(n):
    ref = scan_points(seq.scan(i), cfg, query=False)
    qry = scan_points(seq.scan(i + 1), cfg, query=True)
    w = window_of(qry, cfg)
    t0 = time.perf_counter()
    fld = build_likelihood_field(ref, cfg.resolution_m, cfg.sigma_m, w.pad_cells, cfg.kernel_cutoff_sigmas, cfg.segment_max_gap_m)
    t1 = time.perf_counter()
    pyr = S.box_max(fld, w)
    t2 = time.perf_counter()
    levels, sizes = pyr.levels, np.asarray(pyr.sizes, np.int64)
    depth, h, ww = levels.shape
    need = (1 << (w.depth - 1)) + 2 * w.top_blur_cells
    size_lev = np.searchsorted(sizes, np.arange(need + 1)).astype(np.int64)
    px, py = S._xy(qry)
    pcls = w.point_classes(qry)
    hmap = S._heading_map(w.angles, np.asarray(w.init, np.float64), fld.affine)
    bounds = np.array(S._keep_bounds(fld, w.linear_cells + w.top_blur_cells), np.int64)
    args = (levels.reshape(depth, h * ww), size_lev, ww, px, py, pcls, hmap, bounds, w.linear_cells, w.angular_levels,
            w.depth - 1, w._blur, w._class_blur, *S._prior_arrays(None, w))
    known = np.full(4, -1, np.int64)
    known[0] = S.NO_SCORE
    S._bnb(*args, -1, 1, known) if i == 0 else None
    t3 = time.perf_counter()
    best, k, r, c, ev, _, _ = S._bnb(*args, -1, 1, known)
    t4 = time.perf_counter()
    known[:] = (best, k, r, c)
    best2, k2, r2, c2, ev2, _, _ = S._bnb(*args, -1, 1, known)
    t5 = time.perf_counter()
    same += (best, k, r, c) == (best2, k2, r2, c2)
    t_fld += t1 - t0
    t_box += t2 - t1
    t_plain += t4 - t3
    t_seed += t5 - t4
print(f"{n} pairs: field {1e3*t_fld/n:.3f} box {1e3*t_box/n:.3f} bnb plain {1e3*t_plain/n:.3f} seeded-with-optimum {1e3*t_seed/n:.3f} ms; same {same}")
