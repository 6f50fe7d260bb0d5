"""The cost study's runs: a network checkpoint in each regime, with search settings given on the command line.

python results/cost/lite_study.py CHECKPOINT DATA SPLIT ROW [ROW ...]

A ROW is ``csm-bnb``, ``csm-bnb-wide``, ``network`` or ``hybrid`` (the checkpoint's own setting), ``network:keyframe-search`` /
``hybrid:keyframe-wide`` (a preset), either followed by ``;field=value`` search or hybrid options (values as
Python literals: ``"network:keyframe-search;screen_passes=1;starts=[(0, 0, 0), (0.7, 0, 0)]"``). Prints per row: failed steps,
seg10, ms per pair, and the network's passes per pair (rows it ran / pairs). Reference poses are read only to
score. Timings: this CPU (named first), the load is printed with it; compare rows of one run only. THREADS=N in
the environment fixes the thread count (default 0: the thread tuner's choice, which may differ between rows).
"""

import ast
import os
import sys

from baselines.methods import csm, csm_coarse_to_fine, hybrid, network
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate
from gridodom.report import machine_info
from gridodom.speed import count_passes

THREADS = int(os.environ.get("THREADS", "0"))  # CPU threads (0: follow the machine's load, gridodom.threads)


def build(checkpoint: str, row: str):
    kind, _, rest = row.partition(":")
    preset, *opts = rest.split(";") if rest else [""]
    kw = {}
    for o in opts:
        k, _, v = o.partition("=")
        kw[k] = ast.literal_eval(v)
    if kind == "network":
        est = network(checkpoint, preset=preset, precision="auto", **kw)
        return est, est
    if kind == "hybrid":
        est = hybrid(checkpoint, preset=preset, **kw)
        return est, est.network
    if row == "csm-bnb":
        return csm("configs/csm.yaml"), None
    if row == "csm-bnb-wide":
        return csm_coarse_to_fine("configs/csm.yaml", preset="wide", name="csm-bnb-wide"), None
    raise SystemExit(f"row {row!r}: network, hybrid, csm-bnb or csm-bnb-wide")


def main(checkpoint: str, data: str, split: str, rows: list[str]) -> None:
    m = machine_info()
    print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); threads {THREADS or 'tuned'}; load {os.getloadavg()[0]:.2f}",
          flush=True)
    seqs = load_sequences([data], split)
    for row in rows:
        est, net = build(checkpoint, row)
        seen = count_passes(net) if net is not None else {"rows": 0}
        s = evaluate(est, seqs, progress=False, threads=THREADS).summary
        failed = round(s["fail_rate"] * s["steps"])
        print(f"{data} {split} {row}: failed {100 * s['fail_rate']:.1f} % ({failed} of {s['steps']}), seg10 "
              f"{s['seg10_trans_pct']:.2f} % / {s['seg10_rot_deg_per_m']:.3f} deg/m, {s['ms_per_pair']:.2f} ms/pair, "
              f"{seen['rows'] / s['steps']:.1f} passes/pair; load {os.getloadavg()[0]:.2f}", flush=True)
        if hasattr(est, "counts_note"):
            print(f"  {est.counts_note()}", flush=True)


if __name__ == "__main__":
    if len(sys.argv) < 5:
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:])
