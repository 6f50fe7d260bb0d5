"""Preview pictures of a simulator config's worlds with their trajectories, into a folder.

Renders one world of every kind of a config's split (``render.render_preview``)::

    python -m data_tools.sim.preview --config configs/sim.yaml --out results/sim_previews
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from data_tools.sim.config import SimConfig, resolve
from data_tools.sim.dataset import plan_split, simulate_sequence
from data_tools.sim.render import render_preview
from gridodom.cli import run_main
from gridodom.config import load_config
from gridodom.io import atomic_write_bytes

__all__ = ["main"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m data_tools.sim.preview", description=__doc__.split("\n\n")[0])
    p.add_argument("--config", type=Path, default=Path("configs/sim.yaml"))
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--split", default="test", choices=["train", "val", "test"])
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--count", type=int, default=None, help="how many worlds (default: every world of the split)")
    args = p.parse_args(argv)
    res = resolve(load_config(SimConfig, args.config, args.overrides))
    jobs = plan_split(res, args.split)[: args.count]
    for job in jobs:
        sim = simulate_sequence(res, job)
        png = render_preview(sim.world, sim.sequence.poses, sim.people, sim.title)
        atomic_write_bytes(args.out / f"{job.name}.png", png)
        print(args.out / f"{job.name}.png")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
