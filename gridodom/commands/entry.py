"""The ``gridodom`` console script: ``gridodom [--version] COMMAND [ARGS ...]``.

Each subcommand is the ``main(argv)`` of one command module, imported only when that subcommand runs, so that
``gridodom --version`` and a subcommand's ``--help`` load no more than that command needs (no torch for the
matchers).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from gridodom import __version__
from gridodom.cli import run_main

__all__ = ["SUBCOMMANDS", "main"]


def _odometry(argv):
    from gridodom.commands import odometry
    return odometry.main(argv)


def _train(argv):
    from gridodom.commands import train
    return train.main(argv)


def _evaluate(argv):
    from gridodom.commands import evaluate
    return evaluate.main(argv)


def _compare(argv):
    from gridodom.commands import compare
    return compare.main(argv)


def _label(argv):
    from gridodom.commands import label
    return label.main(argv)


def _adapt(argv):
    from gridodom.commands import adapt
    return adapt.main(argv)


def _export(argv):
    from gridodom.commands import export
    return export.main(argv)


def _bench(argv):
    from gridodom.commands import bench
    return bench.main(argv)


def _simulate(argv):
    from data_tools import simulate
    return simulate.main(argv)


def _import_carmen(argv):
    from data_tools import carmen
    return carmen.main(argv)


def _import_rosbag(argv):
    from data_tools import rosbag
    return rosbag.main(argv)


def _inspect(argv):
    from data_tools import inspect
    return inspect.main(argv)


def _csm(argv):
    from baselines.csm import __main__ as csm
    return csm.main(argv)


def _scan1d(argv):
    from baselines.scan1d import __main__ as scan1d
    return scan1d.main(argv)


# name: (what it does, its main); the order is the order of --help
SUBCOMMANDS: dict[str, tuple[str, Callable]] = {
    "odometry": ("a trajectory, its covariances and a map from a CARMEN log, ROS bag or data set", _odometry),
    "train": ("train a network (default: the grid network on the built-in simulator)", _train),
    "evaluate": ("run a checkpoint on sequences with reference poses: trajectories and metrics", _evaluate),
    "compare": ("every method on every benchmark: the tables and plots of results/", _compare),
    "label": ("training labels for a real log from its scans alone (the exact matcher)", _label),
    "adapt": ("fine-tune the shipped network on your own unlabelled log (labels from its scans)", _adapt),
    "export": ("export a checkpoint (ONNX, torch.export program, release weights)", _export),
    "bench": ("speed of the rasterizer and the network on this machine", _bench),
    "simulate": ("build a simulated data set", _simulate),
    "import-carmen": ("import a CARMEN log into a data set", _import_carmen),
    "import-rosbag": ("import a ROS 1 / ROS 2 bag into a data set", _import_rosbag),
    "inspect": ("summary table and picture of a data set", _inspect),
    "csm": ("the correlative scan matcher: evaluate, fit-noise, bench", _csm),
    "scan1d": ("the 1D panoramic-scan network: bench", _scan1d),
}


def _parser() -> argparse.ArgumentParser:
    width = max(map(len, SUBCOMMANDS))
    listing = "\n".join(f"  {name:{width}s}  {what}" for name, (what, _) in SUBCOMMANDS.items())
    p = argparse.ArgumentParser(
        prog="gridodom", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Learned 2D lidar odometry, and the matchers it is measured against.",
        epilog=f"commands:\n{listing}\n\n'gridodom COMMAND --help' tells more about one.")
    p.add_argument("--version", action="version", version=f"gridodom {__version__}")
    p.add_argument("command", choices=list(SUBCOMMANDS), metavar="COMMAND", help="one of the commands below")
    p.add_argument("args", nargs=argparse.REMAINDER, help="the command's own arguments")
    return p


def main(argv=None) -> int:
    """Parse the subcommand and run it; its exit code."""
    a = _parser().parse_args(argv)
    _, run = SUBCOMMANDS[a.command]
    return run_main(run, a.args)


if __name__ == "__main__":
    sys.exit(main())
