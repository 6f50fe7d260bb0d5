"""The comparison's text: markdown and CSV tables, the method notes, the "In short" lines, the headline.

Plain functions from metric rows (dicts of ``gridodom.metrics`` keys plus ``method``, or ``absent`` and why)
to strings; they open no file.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from gridodom.commands.compare.spec import BenchmarkSpec, MethodSpec
from gridodom.report import format_value

__all__ = ["TABLE_COLUMNS", "HEADLINE_COLUMNS", "NEAR_BEST_DRIFT", "REFERENCE_FACTORIES", "table_markdown",
           "table_csv", "table2_markdown", "pareto_front", "method_notes", "benchmark_summary",
           "headline_markdown"]

TABLE_COLUMNS = (
    ("method", "method"), ("steps", "steps"), ("rms_trans_m", "RMS m"), ("rms_rot_deg", "RMS deg"),
    ("mae_dx_m", "MAE dx m"), ("mae_dy_m", "MAE dy m"), ("mae_dtheta_deg", "MAE dth deg"),
    ("fail_rate", "fail"), ("drift_rms_m", "drift RMS m"), ("drift_rms_deg", "drift RMS deg"),
    ("end_trans_m", "end m"), ("end_rot_deg", "end deg"), ("end_pct", "end %"),
    ("seg2_trans_pct", "seg2 %"), ("seg5_trans_pct", "seg5 %"), ("seg10_trans_pct", "seg10 %"),
    ("seg20_trans_pct", "seg20 %"), ("seg2_rot_deg_per_m", "seg2 deg/m"),
    ("seg5_rot_deg_per_m", "seg5 deg/m"), ("seg10_rot_deg_per_m", "seg10 deg/m"),
    ("seg20_rot_deg_per_m", "seg20 deg/m"), ("nees_mean", "NEES"), ("cov95_coverage", "cov95"),
    ("ms_per_pair", "ms/pair"), ("run_ms_per_pair", "run ms/pair"), ("cpu_ms_per_pair", "CPU ms/pair"),
    ("pairs_per_s", "pairs/s"), ("parameters", "params"),
)

HEADLINE_COLUMNS = (
    ("method", "method"), ("rms_trans_m", "RMS m"), ("rms_rot_deg", "RMS deg"), ("fail_rate", "fail"),
    ("seg10_trans_pct", "seg10 %"), ("seg10_rot_deg_per_m", "seg10 deg/m"), ("end_trans_m", "end m"),
    ("end_pct", "end %"), ("nees_mean", "NEES"), ("ms_per_pair", "ms/pair"), ("cpu_ms_per_pair", "CPU ms/pair"),
)

NEAR_BEST_DRIFT = 1.5  # "as good": within this factor of the least 10 m drift

REFERENCE_FACTORIES = ("zero_motion", "raw_odometry")  # rows for scale, left out of the summary


def _cell(v, key):
    if key == "parameters":
        return "-" if v is None else f"{int(v):,}"
    return format_value(v, key)


def table_markdown(rows: list[dict], columns=TABLE_COLUMNS) -> str:
    head = "| " + " | ".join(c[1] for c in columns) + " |"
    sep = "|" + "|".join(" --- " for _ in columns) + "|"
    body = []
    for r in rows:
        if r.get("absent"):
            body.append("| " + r["method"] + " | " + f"absent: {r['absent']}" + " |" * (len(columns) - 1))
        else:
            body.append("| " + " | ".join(_cell(r.get(k), k) for k, _ in columns) + " |")
    return "\n".join([head, sep, *body]) + "\n"


def table_csv(rows: list[dict], columns=TABLE_COLUMNS) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow([k for k, _ in columns] + ["absent"])
    for r in rows:
        vals = []
        for k, _ in columns:
            v = r.get(k)
            vals.append("" if v is None or (isinstance(v, float) and not math.isfinite(v)) else v)
        w.writerow(vals + [r.get("absent", "")])
    return buf.getvalue()


def table2_markdown(per_seq: dict[str, list[dict]], methods: list[str]) -> str:
    """The first paper's Table 2: RMS drift and end-of-trajectory error per test trajectory."""
    head = "| trajectory | " + " | ".join(f"{m} RMS (m, deg) | {m} end (m, deg)" for m in methods) + " |"
    sep = "|" + "|".join(" --- " for _ in range(1 + 2 * len(methods))) + "|"
    names = []
    for m in methods:
        for r in per_seq.get(m, []):
            if r["name"] not in names:
                names.append(r["name"])
    body = []
    for n in names:
        cells = [n]
        for m in methods:
            r = next((x for x in per_seq.get(m, []) if x["name"] == n), None)
            if r is None:
                cells += ["-", "-"]
            else:
                cells.append(f"{_cell(r['drift_rms_m'], 'drift_rms_m')}, {_cell(r['drift_rms_deg'], 'x')}")
                cells.append(f"{_cell(r['end_trans_m'], 'end_trans_m')}, {_cell(r['end_rot_deg'], 'x')}")
        body.append("| " + " | ".join(cells) + " |")
    return "\n".join([head, sep, *body]) + "\n"


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points (cost, error) that no other point beats on both, by increasing cost."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def method_notes(rows: list[dict], methods: dict[str, MethodSpec]) -> str:
    """The descriptions of the methods in ``rows`` (what each is, what it cannot cover), as a list."""
    lines = []
    for r in rows:
        name = r["method"].split(" (first ")[0]
        m = methods.get(name)
        if m is not None and m.description:
            lines.append(f"- {name}: {m.description}\n")
    return ("\n" + "".join(lines)) if lines else ""


def benchmark_summary(rows: list[dict], methods: list[MethodSpec] = ()) -> str:
    """What a benchmark's table says, from its rows: the least 10 m drift, the fewest failed steps, and the
    fastest method that drifts within ``NEAR_BEST_DRIFT`` of the least (the comparison writes it; not by hand).
    The rows of ``methods`` built by ``REFERENCE_FACTORIES`` (zero motion, raw odometry) are left out."""
    refs = {m.name for m in methods if m.factory in REFERENCE_FACTORIES}
    rows = [r for r in rows if r["method"] not in refs]
    def num(r, k):
        v = r.get(k)
        return float(v) if isinstance(v, (int, float)) and np.isfinite(v) else None

    rated = [r for r in rows if num(r, "seg10_trans_pct") is not None and num(r, "ms_per_pair") is not None]
    if not rated:
        return ""

    def says(r):
        return (f"`{r['method']}` ({format_value(r['seg10_trans_pct'])} % / {format_value(r['seg10_rot_deg_per_m'])}"
                f" deg/m per 10 m, {format_value(r['fail_rate'], 'fail_rate')} failed, "
                f"{format_value(r['ms_per_pair'])} ms/pair)")

    drift = min(rated, key=lambda r: (num(r, "seg10_trans_pct"), num(r, "ms_per_pair")))
    fail = min(rated, key=lambda r: (num(r, "fail_rate") or 0.0, num(r, "seg10_trans_pct")))
    near = [r for r in rated if num(r, "seg10_trans_pct") <= NEAR_BEST_DRIFT * num(drift, "seg10_trans_pct")]
    fast = min(near, key=lambda r: num(r, "ms_per_pair"))
    out = [f"In short: the least drift, {says(drift)}"]
    if fail is not drift and (num(fail, "fail_rate") or 0.0) < (num(drift, "fail_rate") or 0.0):
        out.append(f"the fewest failed steps, {says(fail)}")
    if fast is not drift:
        out.append(f"the fastest within {NEAR_BEST_DRIFT:g}x of that drift, {says(fast)}")
    return "; ".join(out) + ".\n\n"


def headline_markdown(results: dict[str, list[dict]], benches: list[BenchmarkSpec], provenance: str,
                      methods: list[MethodSpec] = ()) -> str:
    """One short table per benchmark: the figures that answer "which drifts least, at what cost?"."""
    parts = ["# Headline: every method on every benchmark\n\n", provenance, "\n\n",
             "Per-step RMS error, failure rate, 10 m segment drift (translation % of distance, heading deg per m), "
             "end-of-trajectory error (m and % of path), mean NEES (3 = calibrated) and time per pair: wall-clock "
             "(ms/pair) and CPU time of all the process's threads (CPU ms/pair; above ms/pair where a method "
             "uses more than one core). "
             "Full tables (MAE, 2/5/20 m segments, coverage, pairs/s, parameters) are in each benchmark's file.\n"]
    for b in benches:
        if b.name not in results:
            continue
        parts.append(f"\n## {b.name}\n\n{b.description}\n\n")
        parts.append(benchmark_summary(results[b.name], methods))
        parts.append(table_markdown(results[b.name], HEADLINE_COLUMNS))
        parts.append(method_notes(results[b.name], {m.name: m for m in methods}))
    return "".join(parts)
