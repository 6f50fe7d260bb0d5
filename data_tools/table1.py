"""Reproduce Table 1 of the second paper: collisions per frame and array density vs beta.

Usage::

    python -m data_tools.table1 [--config configs/sim.yaml] [--split test] [--out results/table1.md]

Simulates the trajectories of one split of a simulator config (in memory) with
its sensor profile (by default the RPLidar A2 at 10 Hz) and, as a variant,
with the profile's rotation rate changed (``--variant-rate-hz``, default 12 Hz:
fewer samples per turn), bins every scan with ``gridodom.binning`` for each
beta, and writes a Markdown table next to the paper's values with the
returns per frame that explain the differences.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from data_tools.sim.config import SimConfig, resolve
from data_tools.sim.dataset import plan_split, simulate_sequence
from gridodom.binning import binning_stats, num_bins
from gridodom.cli import run_main
from gridodom.config import load_config
from gridodom.io import atomic_write_text

__all__ = ["PAPER", "table1_rows", "main"]

# beta (deg): (collisions per frame, array density) as printed in the paper's Table 1
PAPER = {0.10: (0.05, 0.09), 0.25: (0.13, 0.22), 0.50: (0.48, 0.46), 1.0: (2.54, 0.89)}


def table1_rows(sequences, betas) -> dict:
    """{beta: (mean collisions per frame, mean density, mean returns per frame)} over all scans."""
    out = {}
    for beta in betas:
        coll, dens, ret = [], [], []
        for seq in sequences:
            st = binning_stats(seq.ranges, seq.angles, beta)
            coll.append(st.collisions)
            dens.append(st.density)
            ret.append(st.returns)
        out[beta] = (float(np.concatenate(coll).mean()), float(np.concatenate(dens).mean()),
                     float(np.concatenate(ret).mean()))
    return out


def _simulate(res, split):
    return [simulate_sequence(res, job).sequence for job in plan_split(res, split)]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m data_tools.table1", description=__doc__.split("\n\n")[0])
    p.add_argument("--config", type=Path, default=Path("configs/sim.yaml"))
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--split", default="test", choices=["train", "val", "test"])
    p.add_argument("--variant-rate-hz", type=float, default=12.0,
                   help="rotation rate of the variant column (0: no variant)")
    p.add_argument("--betas", type=float, nargs="+", default=sorted(PAPER))
    p.add_argument("--out", type=Path, default=Path("results/table1.md"))
    args = p.parse_args(argv)
    for b in args.betas:
        num_bins(b)  # reject a beta that does not divide 360 before simulating
    res = resolve(load_config(SimConfig, args.config, args.overrides))
    seqs = _simulate(res, args.split)
    main_rows = table1_rows(seqs, args.betas)
    variant = None
    if args.variant_rate_hz:
        vres = resolve(load_config(SimConfig, args.config,
                                   args.overrides + [f"sensor.rate_hz={args.variant_rate_hz}"]))
        variant = (vres, table1_rows(_simulate(vres, args.split), args.betas))
    text = _markdown(args, res, seqs, main_rows, variant)
    atomic_write_text(args.out, text)
    print(text)
    return 0


def _markdown(args, res, seqs, rows, variant) -> str:
    s = res.sensor
    frames = sum(len(q) for q in seqs)
    beams = np.concatenate([np.isfinite(q.angles).sum(1) for q in seqs])
    step = 360.0 * s.rate_hz / s.samples_per_s if s.samples_per_s else s.angular_step_deg
    name = f"sim {s.rate_hz:g} Hz"
    head = ["beta (deg)", "N", "paper: collisions / frame", "paper: density",
            f"{name}: collisions / frame", f"{name}: density", f"{name}: returns / frame"]
    if variant:
        vn = f"sim {variant[0].sensor.rate_hz:g} Hz"
        head += [f"{vn}: collisions / frame", f"{vn}: density", f"{vn}: returns / frame"]
    lines = [
        "# Table 1 of the second paper, reproduced in simulation",
        "",
        f"Written by `python -m data_tools.table1 --config {args.config} --split {args.split}"
        + (f" --variant-rate-hz {args.variant_rate_hz:g}" if variant else "")
        + "".join(f" --set {o}" for o in args.overrides) + f" --out {args.out}`.",
        "",
        f"Frames: the {len(seqs)} `{args.split}` trajectories of `{args.config}` (seed {res.cfg.seed}), "
        f"{frames} scans of the `{s.name}` profile: {s.samples_per_s or 0:g} samples/s, {s.rate_hz:g} Hz "
        f"(about {step:.2f} deg between beams, {beams.min()}-{beams.max()} beams per scan), "
        f"{s.min_range_m:g}-{s.max_range_m:g} m, {s.dropout_prob:.0%} random dropouts, no return beyond "
        f"{s.grazing_dropout_deg:g} deg incidence, random first angle and {s.angle_jitter_deg:g} deg angle jitter. "
        "A collision is a return that lands in an already occupied bin (returns minus occupied bins); "
        "density is occupied bins / N.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "|".join(" --- " for _ in head) + "|",
    ]
    for beta in args.betas:
        pc, pd = PAPER.get(round(beta, 2), (math.nan, math.nan))
        c, d, r = rows[beta]
        cells = [f"{beta:g}", str(num_bins(beta)), _f(pc, 2), _pct(pd), f"{c:.2f}", _pct(d), f"{r:.0f}"]
        if variant:
            vc, vd, vr = variant[1][beta]
            cells += [f"{vc:.2f}", _pct(vd), f"{vr:.0f}"]
        lines.append("| " + " | ".join(cells) + " |")
    r10 = rows[args.betas[0]][2]
    implied = [PAPER[b][1] * num_bins(b) + PAPER[b][0] for b in sorted(PAPER)]
    lines += [
        "",
        "## Why the figures differ",
        "",
        "- Returns per frame fix the density: a frame with R returns fills at most R of N bins. The paper's "
        "densities and collisions imply R = density x N + collisions = "
        + ", ".join(f"{x:.0f}" for x in implied)
        + f" returns per frame for its four betas, i.e. about {np.mean(implied):.0f}. The simulated "
        f"{s.rate_hz:g} Hz profile delivers {r10:.0f} returns per frame (of "
        f"{np.mean(beams):.0f} samples per turn, less dropouts, grazing surfaces and beams beyond "
        f"{s.max_range_m:g} m), so its density is {_compare(rows, args.betas)} the paper's, and at "
        f"beta = 1 deg, where beams ({step:.2f} deg apart) are denser than bins, "
        f"{rows[max(args.betas)][0]:.0f} returns per frame share a bin: the paper's 2.54 says its "
        "beams were more than 1 deg apart.",
    ]
    if variant:
        vr = variant[1][args.betas[0]][2]
        lines.append(
            f"- At {variant[0].sensor.rate_hz:g} Hz the same sensor takes "
            f"{variant[0].sensor.samples_per_s / variant[0].sensor.rate_hz:.0f} samples per turn "
            f"(about {360 * variant[0].sensor.rate_hz / variant[0].sensor.samples_per_s:.2f} deg apart) and "
            f"returns {vr:.0f} per frame: densities "
            + " / ".join(_pct(variant[1][b][1]) for b in args.betas)
            + f" and {variant[1][max(args.betas)][0]:.2f} collisions at beta = {max(args.betas):g} deg, "
            "near the paper's, which suggests the paper's unit turned at about that rate or took about "
            "that many samples per turn (the RPLidar A2 turns at 5-15 Hz; the paper states neither).")
    lines += [
        "- Collisions at betas below the beam spacing need two beams closer than a bin. In the profile "
        f"they come from the {s.turn_overlap_samples} sample(s) per scan taken past the turn's start mark, "
        "which overlap the first beams at a random offset below one step, and from the "
        f"{s.angle_jitter_deg:g} deg jitter of each sample's angle; like the paper's they grow about in "
        "proportion to beta. The paper's 0.05 / 0.13 at 0.1 / 0.25 deg fit about one such overlap per "
        "frame; its 0.48 at 0.5 deg asks for somewhat more angle irregularity than the profile has.",
        "- The range limit matters through the environment: beams that meet nothing within "
        f"{s.max_range_m:g} m (open halls, long corridors) are lost, which lowers R and the density; "
        "the paper's rooms are not described.",
        "",
    ]
    return "\n".join(lines)


def _compare(rows, betas) -> str:
    diff = [rows[b][1] - PAPER[b][1] for b in betas if b in PAPER]
    if diff and all(d > 0.005 for d in diff):
        return "higher than"
    if diff and all(d < -0.005 for d in diff):
        return "lower than"
    return "close to"


def _f(v, nd):
    return "-" if not math.isfinite(v) else f"{v:.{nd}f}"


def _pct(v):
    return "-" if not math.isfinite(v) else f"{100 * v:.0f} %"


if __name__ == "__main__":
    sys.exit(run_main(main))
