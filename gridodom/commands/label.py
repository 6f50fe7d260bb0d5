"""Labels from the scans alone: ``python -m gridodom.label INPUT --out DIR [--method auto|csm|csm-wide|...]``.

A real log without reference poses becomes training data: every consecutive
pair is matched by the exact CSM (``gridodom.odometry``'s methods: the wide
coarse-to-fine window, or the window and prior on the wheel odometry where the
data have it), forwards and backwards. A step is kept when both matches
succeed, they agree (the backward estimate is the inverse of the forward one
within ``max_disagreement_m`` / ``max_disagreement_deg``) and the forward
covariance is tight (its largest translation deviation at most
``max_std_factor`` times the sequence's median: a corridor's long ellipse is not
a label, whatever the matcher's calibration) and, with ``min_agreement_factor``,
the scans agree under it (the share of their points the other scan confirms,
``gridodom.agreement``, at least that factor times the sequence's median). The kept steps form segments of consecutive
scans; each segment of at least ``min_segment_scans`` scans is written as a
sequence whose poses are its chained labels, so the trainer's pairs within a
few frames carry the matcher's relative poses. The log's own reference poses
are never read for the labels (only ``--score-against-reference`` reads them,
to print how good the labels are).

Steps: ``label_steps`` (match both ways, judge each step), ``segments`` (runs of
kept steps), ``labelled_sequences`` (the segments with chained poses),
``label`` (all sequences, a report; nothing written when nothing is kept).
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from data_tools.readers import read_input
from gridodom import se2
from gridodom.agreement import scan_agreement
from gridodom.cli import run_main
from gridodom.commands.odometry import (
    build_method,
    check_wheel_odometry,
    method_choice,
)
from gridodom.errors import DataFormatError
from gridodom.io import load_dataset, load_sequence, write_dataset
from gridodom.presets import CSM_CONFIG
from gridodom.scan import Sequence

__all__ = ["LabelRules", "StepLabels", "label_steps", "segments", "labelled_sequences", "labelling_method",
           "label_sequences", "label", "main"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class LabelRules:
    """When a matched step is a label."""

    max_disagreement_m: float = 0.05  # forward vs inverse of backward, translation
    max_disagreement_deg: float = 1.0  # and heading
    max_std_factor: float = 2.5  # largest translation deviation of the forward covariance, x the sequence's median
    min_agreement_factor: float = 0.0  # share of scan points confirmed under the match, x the median (0: not asked)
    min_segment_scans: int = 10  # shorter runs of kept steps are dropped


@dataclass
class StepLabels:
    """Per consecutive step of one sequence: the forward estimate and why it was (not) kept."""

    poses: np.ndarray  # (N - 1, 3) forward estimates, scan i+1 in the frame of scan i
    kept: np.ndarray  # (N - 1,) bool
    failed: np.ndarray  # (N - 1,) bool: a match of either direction failed
    disagree: np.ndarray  # (N - 1,) bool: both matched, forward and backward disagree
    loose: np.ndarray  # (N - 1,) bool: agreed, covariance too wide
    unconfirmed: np.ndarray | None = None  # (N - 1,) bool: tight, but the scans' points agree too little under it

    def counts(self) -> dict[str, int]:
        return {"steps": len(self.kept), "kept": int(self.kept.sum()), "failed": int(self.failed.sum()),
                "disagree": int(self.disagree.sum()), "loose": int(self.loose.sum()),
                "unconfirmed": 0 if self.unconfirmed is None else int(self.unconfirmed.sum())}


def label_steps(est, seq: Sequence, rules: LabelRules) -> StepLabels:
    """Match every consecutive pair of ``seq`` both ways with ``est`` (a PairEstimator) and judge each step."""
    i = np.arange(len(seq) - 1)
    fwd = est.estimate(seq, i, i + 1)
    bwd = est.estimate(seq, i + 1, i)
    failed = ~(fwd.ok & bwd.ok)
    gap = se2.relative(fwd.poses, se2.inverse(bwd.poses))  # identity when the two agree
    apart = (np.hypot(gap[:, 0], gap[:, 1]) > rules.max_disagreement_m) | (
        np.degrees(np.abs(gap[:, 2])) > rules.max_disagreement_deg)
    std = np.full(len(i), np.inf)  # largest translation deviation; a method without covariances: unknown
    if fwd.cov is not None:
        finite = np.isfinite(fwd.cov).all(axis=(1, 2))
        std[finite] = np.sqrt(np.maximum(np.linalg.eigvalsh(fwd.cov[finite, :2, :2])[:, -1], 0.0))
    matched = ~failed & np.isfinite(std)
    typical = np.median(std[matched]) if matched.any() else np.inf  # of the matched steps only
    wide = ~(std <= rules.max_std_factor * typical)
    disagree = ~failed & apart
    loose = ~failed & ~apart & wide
    kept = ~(failed | apart | wide)
    unconfirmed = np.zeros(len(i), bool)
    if rules.min_agreement_factor > 0 and kept.any():
        k = np.flatnonzero(kept)
        share = scan_agreement(seq.ranges[k], seq.angles[k], seq.ranges[k + 1], seq.angles[k + 1],
                               fwd.poses[k][None])[0]
        unconfirmed[k] = share < rules.min_agreement_factor * np.median(share)
        kept &= ~unconfirmed
    return StepLabels(fwd.poses, kept, failed, disagree, loose, unconfirmed)


def segments(kept: np.ndarray, min_scans: int) -> list[tuple[int, int]]:
    """Maximal runs of kept steps as scan ranges [first, last] with at least ``min_scans`` scans."""
    out, start = [], None
    for k, ok in enumerate(np.append(kept, False)):
        if ok and start is None:
            start = k
        elif not ok and start is not None:
            if k - start + 1 >= min_scans:  # steps start..k-1 join scans start..k
                out.append((start, k))
            start = None
    return out


def labelled_sequences(seq: Sequence, steps: StepLabels, rules: LabelRules) -> list[Sequence]:
    """One sequence per segment, its poses the chained labels (the first scan at the origin)."""
    out = []
    for n, (a, b) in enumerate(segments(steps.kept, rules.min_segment_scans)):
        sub = seq.subset(np.arange(a, b + 1), name=f"{seq.name}-label{n:02d}")
        out.append(dataclasses.replace(sub, poses=se2.accumulate(np.zeros(3), steps.poses[a:b])))
    return out


def _with_splits(path, split: str) -> list[tuple[Sequence, str]]:
    """The input's sequences with the split each goes to: a data set folder's own (filtered by ``split``,
    comma-separated), anything else ``split``'s first name."""
    p = Path(path)
    wanted = split.split(",")
    if p.is_dir() and (p / "manifest.json").is_file():
        ds = load_dataset(p)
        return [(load_sequence(p / e.file), e.split) for e in ds.entries if split == "all" or e.split in wanted]
    return [(s, wanted[0]) for s in read_input(p)]


def labelling_method(sequences: list[Sequence], method: str = "auto", csm_config: str = CSM_CONFIG) -> tuple[str, str]:
    """(the method that labels ``sequences``, why): ``method`` itself, or for ``auto`` the matcher that ``gridodom
    odometry`` would choose on them short of a network (on a keyframe log the wide matcher, not the hybrid: labels
    come from the scans and the matcher alone), odometry the scans contradict left out."""
    if method != "auto":
        return method, "asked for"
    choice = method_choice(sequences, None, odometry=check_wheel_odometry(sequences, csm_config=csm_config),
                           learned=False)
    return choice.name, choice.reason


def label_sequences(pairs: list[tuple[Sequence, str]], name: str, rules: LabelRules = LabelRules(),
                    csm_config: str = CSM_CONFIG, score_reference: bool = False
                    ) -> tuple[list[tuple[Sequence, str]], dict[str, int], list[str]]:
    """Label every ``(sequence, split)`` with method ``name``: the labelled segments with their splits, the step
    counts summed over the sequences (``StepLabels.counts``) and a line per sequence (also logged)."""
    written, report, total = [], [], {}
    for seq, split in pairs:
        est = build_method(name, None, csm_config)
        steps = label_steps(est, dataclasses.replace(seq, poses=None), rules)  # the reference is not read
        parts = labelled_sequences(seq, steps, rules)
        written += [(s, split) for s in parts]
        c = steps.counts()
        for k, v in c.items():
            total[k] = total.get(k, 0) + v
        line = (f"{seq.name} ({split}): kept {c['kept']} of {c['steps']} steps ({100 * c['kept'] / max(c['steps'], 1):.1f} %; "
                f"failed {c['failed']}, forward/backward disagree {c['disagree']}, covariance too wide {c['loose']}"
                + (f", scans agree too little {c['unconfirmed']}" if rules.min_agreement_factor > 0 else "")
                + f"), {len(parts)} segments, {sum(len(s) for s in parts)} scans")
        if score_reference and seq.poses is not None:
            line += _reference_score(seq, steps)
        report.append(line)
        logger.info(line)
    return written, total, report


def label(pairs: list[tuple[Sequence, str]], out, method: str = "auto", rules: LabelRules = LabelRules(),
          csm_config: str = CSM_CONFIG, score_reference: bool = False) -> list[tuple[Sequence, str]]:
    """Label every ``(sequence, split)`` and write the kept segments as a data set at ``out``; a line per
    sequence (what was kept) goes to this module's logger."""
    seqs = [s for s, _ in pairs]
    name, why = labelling_method(seqs, method, csm_config)
    if method == "auto":
        logger.info(f"labels by {name} ({why})")
    written, _, report = label_sequences(pairs, name, rules, csm_config, score_reference)
    if not written:
        raise DataFormatError(f"label: no usable matches in {', '.join(s.name for s in seqs)} "
                              f"(method {name}; no segment of {rules.min_segment_scans} kept scans); nothing written")
    write_dataset(out, written, description=f"labels by {name} from {', '.join(s.name for s in seqs)}",
                  source={"labelled_by": name, "rules": dataclasses.asdict(rules), "report": report})
    return written


def _reference_score(seq: Sequence, steps: StepLabels) -> str:
    err = se2.relative(se2.relative_steps(seq.poses), steps.poses)[steps.kept]
    if not len(err):
        return ""
    t, r = np.hypot(err[:, 0], err[:, 1]), np.degrees(np.abs(err[:, 2]))
    return (f"; against the reference, kept steps: RMS {np.sqrt(np.mean(t * t)):.4f} m / "
            f"{np.sqrt(np.mean(r * r)):.3f} deg, {100 * np.mean((t > 0.2) | (r > 5)):.2f} % off by > 0.2 m or 5 deg")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="gridodom label", description=__doc__.split("\n")[0])
    p.add_argument("input", help="CARMEN log, ROS bag, data set folder or sequence .npz")
    p.add_argument("--out", type=Path, required=True, help="the labelled data set folder to write")
    p.add_argument("--method", default="auto", help="a method of gridodom.odometry (default: what auto picks)")
    p.add_argument("--split", default="all",
                   help="data set folders: the splits to label, comma-separated (kept as they are); other inputs: "
                        "the split the labels go to (default train when 'all')")
    p.add_argument("--to-split", default=None, choices=["train", "val", "test"],
                   help="write every labelled sequence into this split (e.g. a test log's labels for training)")
    p.add_argument("--csm-config", default=CSM_CONFIG)
    p.add_argument("--max-disagreement-m", type=float, default=LabelRules.max_disagreement_m)
    p.add_argument("--max-disagreement-deg", type=float, default=LabelRules.max_disagreement_deg)
    p.add_argument("--max-std-factor", type=float, default=LabelRules.max_std_factor)
    p.add_argument("--min-segment-scans", type=int, default=LabelRules.min_segment_scans)
    p.add_argument("--min-agreement-factor", type=float, default=LabelRules.min_agreement_factor,
                   help="also drop steps whose scans agree less than this times the median under the match (0: off)")
    p.add_argument("--score-against-reference", action="store_true",
                   help="print the labels' error against the input's reference poses (never used for the labels)")
    a = p.parse_args(argv)
    rules = LabelRules(max_disagreement_m=a.max_disagreement_m, max_disagreement_deg=a.max_disagreement_deg,
                       max_std_factor=a.max_std_factor, min_segment_scans=a.min_segment_scans,
                       min_agreement_factor=a.min_agreement_factor)
    split = a.split if a.split != "all" or Path(a.input).is_dir() else "train"
    pairs = _with_splits(a.input, split)
    if a.to_split:
        pairs = [(s, a.to_split) for s, _ in pairs]
    label(pairs, a.out, a.method, rules, a.csm_config, a.score_against_reference)
    print(f"labels: {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
