"""``python -m gridodom.adapt``: the same as ``gridodom adapt`` (gridodom/commands/adapt.py)."""

if __name__ == "__main__":
    import sys

    from gridodom.cli import run_main
    from gridodom.commands.adapt import main

    sys.exit(run_main(main))
