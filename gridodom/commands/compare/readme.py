"""The README's "what to expect" table: per regime and family, the family's method with the least 10 m segment
drift, its failure rate, drift and time per pair. Written between ``<!-- expect:start -->`` and
``<!-- expect:end -->`` from the rows a comparison computes, or from a finished results folder's
``summary.json`` without running anything (``gridodom compare --readme README.md --from-results results``).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import NamedTuple

from gridodom.commands.compare.spec import FAMILIES, CompareConfig, MethodSpec
from gridodom.errors import GridodomError
from gridodom.io import atomic_write_text
from gridodom.metrics import FAIL_ROT_DEG, FAIL_TRANS_M
from gridodom.report import format_value

__all__ = ["EXPECT_START", "EXPECT_END", "ExpectRow", "expect_rows", "expect_markdown", "expect_from_results",
           "check_markers", "write_expect"]

EXPECT_START, EXPECT_END = "<!-- expect:start -->", "<!-- expect:end -->"


class ExpectRow(NamedTuple):
    """One line of the table: a family's best method in a regime, its figures averaged over the regime."""

    regime: str
    family: str
    odometry: bool  # the method takes the wheel odometry
    method: str
    fail_rate: float | None  # share of failed steps (0-1)
    seg10_trans_pct: float  # 10 m segment drift, % of distance
    ms_per_pair: float | None  # wall time per scan pair


def _num(v) -> float | None:
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else None


def _mean(values) -> float | None:
    vals = [_num(v) for v in values]
    return None if not vals or any(v is None for v in vals) else sum(vals) / len(vals)


def expect_rows(results: dict[str, list[dict]], methods: list[MethodSpec],
                regimes: dict[str, list[str]]) -> list[ExpectRow]:
    """Per regime (its benchmarks' names), family, and without / with the wheel odometry: the method with the least
    mean 10 m drift over the regime's benchmarks, the faster on a tie. A method counts only with a scored row on every benchmark of the regime;
    absent rows and rows of part of a benchmark (``"<name> (first N steps)"``) do not count."""
    family = {m.name: m.family for m in methods if m.family}
    odometry = {m.name: m.odometry for m in methods}
    out = []
    for regime, names in regimes.items():
        scored: dict[str, list[dict]] = {}
        for bname in names:
            for r in results.get(bname, []):
                if not r.get("absent") and r["method"] in family and _num(r.get("seg10_trans_pct")) is not None:
                    scored.setdefault(r["method"], []).append(r)
        means = {m: ExpectRow(regime, family[m], odometry[m], m, _mean(r.get("fail_rate") for r in rows),
                              _mean(r["seg10_trans_pct"] for r in rows), _mean(r.get("ms_per_pair") for r in rows))
                 for m, rows in scored.items() if len(rows) == len(names)}
        for fam in FAMILIES:
            for with_odometry in (False, True):
                cands = [e for e in means.values() if e.family == fam and e.odometry == with_odometry]
                if cands:
                    out.append(min(cands, key=lambda e: (e.seg10_trans_pct, e.ms_per_pair or math.inf)))
    return out


def _link(target: Path, readme) -> str:
    """``target`` relative to the README's folder (the working directory without a README)."""
    start = Path(readme).resolve().parent if readme is not None else Path.cwd()
    return Path(os.path.relpath(Path(target).resolve(), start)).as_posix()


def expect_markdown(results: dict[str, list[dict]], cfg: CompareConfig, machine: dict | None, results_dir,
                    readme=None) -> str:
    """The table and the sentence under it; ``machine`` (``report.machine_info``) gives the core count."""
    rows = expect_rows(results, cfg.methods, cfg.readme_regimes)
    lines = ["| regime | family | wheel odometry | best method | fail | seg10 % | ms/pair |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    lines += [f"| {e.regime} | {e.family} | {'yes' if e.odometry else 'no'} | `{e.method}` | "
              f"{format_value(e.fail_rate, 'fail_rate')} | "
              f"{format_value(e.seg10_trans_pct)} | {format_value(e.ms_per_pair)} |" for e in rows]
    cores = (machine or {}).get("cores") or (machine or {}).get("threads")
    cpu = f"a {cores}-core CPU" if cores else "the comparison's CPU"
    regimes = "; ".join(f"{r}: `{names[0]}`" if len(names) == 1 else
                        f"{r}: the mean of {' and '.join(f'`{n}`' for n in names)}"
                        for r, names in cfg.readme_regimes.items())
    families = "; ".join(f"{f}: {what}" for f, what in FAMILIES.items())
    timed = ", rows timed in turns" if cfg.timing_rounds else ""  # compare/timing.py
    text = (f"Each family's least 10 m segment drift ({regimes}): seg10 %, translation drift, % of distance; "
            f"fail, steps more than {FAIL_TRANS_M:g} m or {FAIL_ROT_DEG:g} deg off; ms/pair on {cpu}{timed}. "
            f"Families: {families}. All rows: [results/index.md]({_link(Path(results_dir) / 'index.md', readme)}).")
    return "\n".join(lines) + "\n\n" + text + "\n"


def expect_from_results(results_dir, cfg: CompareConfig, readme=None) -> str:
    """``expect_markdown`` from a finished comparison's ``<results_dir>/summary.json``; the families and regimes
    are ``cfg``'s."""
    path = Path(results_dir) / "summary.json"
    if not path.is_file():
        raise GridodomError(f"{path}: no summary of a finished comparison (run `gridodom compare` first)")
    s = json.loads(path.read_text())
    return expect_markdown(s["benchmarks"], cfg, s.get("machine"), results_dir, readme)


def _split(text: str, path) -> tuple[str, str]:
    """(text up to and with the start marker, text from the end marker on); GridodomError naming ``path``."""
    start, end = text.find(EXPECT_START), text.find(EXPECT_END)
    if start < 0 or end < start:
        raise GridodomError(f"{path}: no {EXPECT_START} ... {EXPECT_END} block to write the table into")
    return text[:start + len(EXPECT_START)], text[end:]


def check_markers(path) -> None:
    """GridodomError naming ``path`` when it is missing or has no expect block."""
    path = Path(path)
    if not path.is_file():
        raise GridodomError(f"{path}: no such README to write the table into")
    _split(path.read_text(), path)


def write_expect(path, block: str) -> None:
    """Replace what lies between the expect markers of the README at ``path`` by ``block``; the rest stays."""
    check_markers(path)
    head, tail = _split(Path(path).read_text(), path)
    atomic_write_text(path, head + "\n" + block + tail)
