"""Reusing finished evaluations: a run folder keeps a method's estimates and the key they were made under.

A comparison stopped near its end should not redo what it finished. Each
finished evaluation leaves ``<folder>/estimates/<sequence>.npz`` (written by
``gridodom.evaluation.evaluate`` as each sequence ends) and, last, a
``<folder>/run.json`` naming the key: the method's and benchmark's config,
the digests of the data, of the files the method reads (checkpoints,
configs) and of the project's code. The next run with an equal key loads
the estimates and recomputes only the metrics.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import json
import logging
from pathlib import Path

from gridodom.errors import GridodomError
from gridodom.evaluation import Evaluation, load_estimates, score
from gridodom.io import atomic_write_json

__all__ = ["code_version", "file_digest", "data_digest", "save_run", "load_run", "forget_run"]

log = logging.getLogger(__name__)

PACKAGES = ("gridodom", "baselines", "data_tools")  # the project's code: a change in any may change results


def file_digest(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """SHA-256 over the source files of the project's packages (found without importing them)."""
    h = hashlib.sha256()
    for pkg in PACKAGES:
        spec = importlib.util.find_spec(pkg)
        if spec is None or not spec.submodule_search_locations:
            continue
        root = Path(next(iter(spec.submodule_search_locations)))
        for f in sorted(root.rglob("*.py")):
            h.update(f.relative_to(root.parent).as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def data_digest(path) -> str:
    """A data set folder by its manifest (which holds every sequence's SHA-256), a single file by its bytes."""
    p = Path(path)
    return file_digest(p / "manifest.json" if p.is_dir() else p)


def _canonical(key: dict) -> str:
    return json.dumps(key, sort_keys=True, default=str)


def forget_run(folder) -> None:
    """Drop the completion record before a new evaluation overwrites the estimates."""
    (Path(folder) / "run.json").unlink(missing_ok=True)


def save_run(folder, key: dict, ev: Evaluation, info: dict | None = None) -> Path:
    """Record that ``ev``'s estimates in ``folder/estimates`` are complete for ``key`` (written last)."""
    return atomic_write_json(Path(folder) / "run.json", {
        "key": json.loads(_canonical(key)), "method": ev.method, "sequences": [r.name for r in ev.results],
        "failures": ev.failures, "info": info or {}})


def load_run(folder, key: dict) -> tuple[Evaluation, dict] | None:
    """The evaluation saved in ``folder`` under an equal ``key`` (metrics recomputed), or None."""
    folder = Path(folder)
    try:
        doc = json.loads((folder / "run.json").read_text())
    except (OSError, ValueError):
        return None
    if _canonical(doc.get("key", {})) != _canonical(key):
        return None
    try:
        results = [load_estimates(folder / "estimates" / f"{n}.npz") for n in doc["sequences"]]
    except (GridodomError, KeyError, TypeError) as e:
        log.warning("%s: saved run unreadable, evaluating again (%s)", folder, e)
        return None
    return score(doc["method"], results, list(doc.get("failures", []))), dict(doc.get("info", {}))
