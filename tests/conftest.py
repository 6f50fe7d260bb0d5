"""Shared fixtures, and a suite-wide check: in CI (CI=true) a skipped test fails the run unless its reason is one
CI cannot help."""

import os

import pytest

from gridodom.io import write_dataset
from tests.synthetic import make_sequence

# reasons a test may skip in CI: hardware this project's CI machine does not have
ALLOWED_SKIP_REASONS = ("needs a CUDA device",)

_skipped: list[tuple[str, str]] = []


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory):
    """Six small synthetic rooms: 4 train, 1 val, 1 test (the tiny training config's data)."""
    root = tmp_path_factory.mktemp("data") / "tiny"
    splits = ["train"] * 4 + ["val", "test"]
    write_dataset(root, [(make_sequence(n=30, beams=180, seed=k, name=f"room{k}", noise_m=0.005), s)
                         for k, s in enumerate(splits)])
    return root


def pytest_runtest_logreport(report):
    if report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        _skipped.append((report.nodeid, reason))


def pytest_sessionfinish(session, exitstatus):
    if os.environ.get("CI", "").lower() not in ("1", "true", "yes"):
        return
    bad = [(n, r) for n, r in _skipped if not any(a in r for a in ALLOWED_SKIP_REASONS)]
    if bad:
        lines = "\n".join(f"  {n}: {r}" for n, r in bad)
        print(f"\nCI: {len(bad)} test(s) skipped without an allowed reason (install the extras the README names):\n"
              f"{lines}")
        session.exitstatus = 1
