"""Command line: ``python -m jointload demo`` (or the ``jointload`` console script)."""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from jointload import __version__


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the process exit code."""
    parser = argparse.ArgumentParser(
        prog="jointload",
        description="Closed-form joint torques and joint reaction forces of planar n-link chains.",
    )
    parser.add_argument("--version", action="version", version=f"jointload {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    demo = commands.add_parser("demo", help="seated leg extension: knee torque, quadriceps force, knee load")
    demo.add_argument("--body-mass", type=float, default=75.0, metavar="KG", help="body mass (default 75 kg)")
    demo.add_argument("--stature", type=float, default=1.75, metavar="M", help="stature (default 1.75 m)")
    demo.add_argument("--load", type=float, default=15.0, metavar="KG", help="ankle weight (default 15 kg)")
    args = parser.parse_args(argv)
    if args.command == "demo":
        from jointload.demo import report

        print(report(args.body_mass, args.stature, args.load))
        return 0
    parser.print_help(sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
