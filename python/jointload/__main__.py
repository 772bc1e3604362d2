"""Command line: ``python -m jointload demo`` and ``python -m jointload landing`` (or the
``jointload`` console script)."""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from jointload import __version__

DEFAULT_PLOT = "jointload-demo-shear.png"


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
    plot = demo.add_mutually_exclusive_group()
    plot.add_argument(
        "--plot",
        default=DEFAULT_PLOT,
        metavar="PATH",
        help=f"where to write the PNG of the shares of the knee shear (needs matplotlib; default {DEFAULT_PLOT})",
    )
    plot.add_argument("--no-plot", action="store_true", help="do not write the plot")
    landing = commands.add_parser(
        "landing", help="single-leg landing: each muscle's induced knee load, spanning the knee or not"
    )
    landing.add_argument("--body-mass", type=float, default=75.0, metavar="KG", help="body mass (default 75 kg)")
    landing.add_argument("--stature", type=float, default=1.75, metavar="M", help="stature (default 1.75 m)")
    args = parser.parse_args(argv)
    if args.command == "landing":
        from jointload.landing import report as landing_report

        print(landing_report(args.body_mass, args.stature))
        return 0
    if args.command == "demo":
        from jointload.demo import leg_extension, report, write_shear_plot

        print(report(args.body_mass, args.stature, args.load))
        if not args.no_plot:
            try:
                import matplotlib  # noqa: F401
            except ImportError:
                print("\n(no plot: matplotlib is not installed; pip install 'jointload[plot]')")
            else:
                path = write_shear_plot(leg_extension(args.body_mass, args.stature, args.load), args.plot)
                print(f"\nshares of the knee shear over the motion: {path}")
        return 0
    parser.print_help(sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
