"""Command line: ``python -m jointload demo`` and ``python -m jointload landing`` (or the
``jointload`` console script)."""

from __future__ import annotations

import argparse
import sys
from typing import Callable, Sequence

from jointload import __version__

DEFAULT_PLOT = "jointload-demo-shear.png"


def _positive(what: str, unit: str, allow_zero: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number > 0 (or >= 0), else a one-line usage error."""

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what}: expected a number of {unit}, found {text!r}") from None
        ok = x >= 0.0 if allow_zero else x > 0.0
        if not (ok and x < float("inf")):
            bound = ">= 0" if allow_zero else "> 0"
            raise argparse.ArgumentTypeError(f"{what}: expected a finite number {bound} {unit}, found {text}")
        return x

    return parse


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the process exit code."""
    parser = argparse.ArgumentParser(
        prog="jointload",
        description="Closed-form joint torques and joint reaction forces of planar n-link chains.",
    )
    parser.add_argument("--version", action="version", version=f"jointload {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    demo = commands.add_parser("demo", help="seated leg extension: knee torque, quadriceps force, knee load")
    mass, stature = _positive("body mass", "kg"), _positive("stature", "m")
    demo.add_argument("--body-mass", type=mass, default=75.0, metavar="KG", help="body mass (default 75 kg)")
    demo.add_argument("--stature", type=stature, default=1.75, metavar="M", help="stature (default 1.75 m)")
    demo.add_argument("--load", type=_positive("ankle weight", "kg", allow_zero=True), default=15.0, metavar="KG",
                      help="ankle weight (default 15 kg)")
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
    landing.add_argument("--body-mass", type=mass, default=75.0, metavar="KG", help="body mass (default 75 kg)")
    landing.add_argument("--stature", type=stature, default=1.75, metavar="M", help="stature (default 1.75 m)")
    args = parser.parse_args(argv)
    if args.command == "landing":
        from jointload.landing import report as landing_report

        print(landing_report(args.body_mass, args.stature))
        return 0
    if args.command == "demo":
        import os

        from jointload.demo import leg_extension, report, write_shear_plot

        if not args.no_plot:
            folder = os.path.dirname(os.path.abspath(args.plot))
            if not os.path.isdir(folder):
                demo.error(f"--plot: expected a path in an existing folder, found {args.plot!r} ({folder} does not exist)")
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
