"""Command line: ``python -m jointload demo``, ``python -m jointload landing`` and
``python -m jointload analyze`` (or the ``jointload`` console script).

Mistakes in the arguments or the files (a missing file, an unknown column, a bad number, an
output that cannot be written) end with one line naming them on stderr and exit status 2;
anything else that fails ends with one line and status 1."""

from __future__ import annotations

import argparse
import sys
from typing import Callable, NoReturn, Sequence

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


PRESETS = ("lower_limb", "upper_limb", "leg_extension")
PLOT_SUFFIXES = (".png", ".pdf", ".svg")

ANALYZE_EXAMPLES = """examples:
  jointload analyze --model lower_limb --body-mass 72 --height 1.78 --kinematics ik.mot \\
      --grf grf.mot --plate 1=ground -o loads.sto --plot loads.png
  jointload analyze --model my_chain.json --kinematics angles.csv --cutoff none -o loads.csv
  jointload analyze --model lower_limb --side left --kinematics ik.mot --grf grf.mot \\
      --plate ground_force_l_=ground --muscles static-optimization -o loads.sto
"""


def _cutoff(text: str) -> float | None:
    if text.strip().lower() == "none":
        return None
    return _positive("cut-off", "Hz")(text)


def _count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--threads: expected a whole number >= 1, found {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"--threads: expected a whole number >= 1, found {n}")
    return n


def _plate(text: str) -> tuple[str, str]:
    key, sep, contact = text.partition("=")
    if not sep or not contact:
        raise argparse.ArgumentTypeError(f"--plate: expected PLATE=CONTACT (e.g. 1=ground), found {text!r}")
    return key, contact


def _folder_of(path: str, flag: str) -> str | None:
    """Why ``path`` cannot be written, or None."""
    import os

    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        return f"{flag}: expected a path in an existing folder, found {path!r} ({folder} does not exist)"
    if not os.access(folder, os.W_OK):
        return f"{flag}: expected a path in a folder you can write to, found {path!r}"
    if os.path.isdir(path):
        return f"{flag}: expected a file path, found the folder {path!r}"
    return None


def _analyze(args: argparse.Namespace, fail: Callable[[str], NoReturn]) -> int:
    """``jointload analyze``: returns the exit code."""
    import os

    import numpy as np

    import jointload as jl

    output = args.output
    if not output.lower().endswith((".sto", ".mot", ".csv")):
        fail(f"-o: expected a .sto, .mot or .csv path, found {output!r}")
    if args.plot is not None and not args.plot.lower().endswith(PLOT_SUFFIXES):
        fail(f"--plot: expected a {', '.join(PLOT_SUFFIXES)} path, found {args.plot!r}")
    if args.grf is None:
        for given, flag in ((args.plate, "--plate"), (args.grf_cutoff, "--grf-cutoff")):
            if given is not None:
                fail(f"{flag}: expected with --grf (a ground-reaction file), found no --grf")
    for path, flag in ((output, "-o"), (args.plot, "--plot")):
        if path is not None:
            reason = _folder_of(path, flag)
            if reason:
                fail(reason)
    if args.plot is not None:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            fail("--plot: needs matplotlib (pip install 'jointload[plot]')")
    tty = sys.stderr.isatty()

    import time

    started = time.monotonic()
    stages = ["reading the motion", "filtering and differentiating the motion"]
    if args.grf:
        stages.append("reading and filtering the ground reaction")
    if args.muscles:
        stages.append("static optimisation")
    stages += ["inverse dynamics", "writing"]

    def progress(stage: str) -> None:
        """On a terminal: the stage, a bar of the stages done and the time so far."""
        if not tty:
            return
        done = next((i for i, s in enumerate(stages) if stage.startswith(s)), len(stages) - 1)
        bar = "#" * (20 * done // len(stages))
        print(f"\r\033[K[{bar:<20}] {stage}… ({time.monotonic() - started:.1f} s)", end="", file=sys.stderr,
              flush=True)

    try:
        if args.model in PRESETS:
            from jointload import models

            if args.model == "leg_extension":
                chain = models.leg_extension(args.body_mass, args.height)
            else:
                builder = models.lower_limb if args.model == "lower_limb" else models.upper_limb
                chain = builder(args.body_mass, args.height, sex=args.sex, side=args.side)
        else:
            if not os.path.isfile(args.model):
                fail(f"--model: expected a model JSON file or one of {', '.join(PRESETS)}, found {args.model!r}")
            with open(args.model, encoding="utf-8") as f:
                chain = jl.Chain.from_json(f.read())
        analysis = jl.analyze(
            chain,
            args.kinematics,
            args.grf,
            plates=dict(args.plate) if args.plate else None,
            cutoff=args.cutoff,
            grf_cutoff=args.grf_cutoff,
            muscles="static_optimization" if args.muscles else None,
            mapping=args.mapping,
            in_degrees=None if args.angles is None else args.angles == "degrees",
            hip_offset=None if args.hip_offset is None else tuple(args.hip_offset),
            threads=args.threads,
            progress=progress,
        )
        progress("writing")
        if output.lower().endswith(".csv"):
            analysis.to_csv(output)
        else:
            analysis.to_sto(output)
        if args.plot is not None:
            analysis.plot(args.plot)
    except (OSError, ValueError, TypeError) as e:  # jointload's errors are ValueErrors
        # The files' or the arguments' fault: one line, status 2.
        if tty:
            print("\r\033[K", end="", file=sys.stderr)
        fail(str(e).splitlines()[0] if str(e) else type(e).__name__)
    except Exception as e:  # noqa: BLE001 - anything else failed during the computation: status 1
        if tty:
            print("\r\033[K", end="", file=sys.stderr)
        first = str(e).splitlines()[0] if str(e) else ""
        print(f"jointload analyze: failed: {type(e).__name__}: {first}", file=sys.stderr)
        return 1
    if tty:
        print("\r\033[K", end="", file=sys.stderr)
    t = analysis.time
    print(f"{len(t)} samples, {t[0]:.3f} to {t[-1]:.3f} s ({analysis.provenance['columns']})")
    lf = analysis.loads.joint_force_in_link_frame(on="distal")
    for k, j in enumerate(chain.joint_names):
        tau, comp, shear = analysis.loads.joint_torque[:, k], lf[:, k, 0], lf[:, k, 1]
        print(
            f"  {j}: torque {np.nanmin(tau):.1f} to {np.nanmax(tau):.1f} N m, compression up to {np.nanmax(comp):.0f} N, "
            f"shear {np.nanmin(shear):.0f} to {np.nanmax(shear):.0f} N"
        )
    if analysis.static_optimization is not None:
        status = analysis.static_optimization.status
        bad = int(np.sum(status != "optimal"))
        if bad:
            print(f"  static optimisation: {bad} of {len(status)} samples not solved (NaN in the file)")
    print(f"joint loads: {output}")
    if args.plot is not None:
        print(f"plot: {args.plot}")
    return 0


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
    analyze = commands.add_parser(
        "analyze",
        help="joint loads from an OpenSim motion file (and ground reaction) to a .sto or .csv",
        description="Joint torques and joint forces from recorded motion: reads the kinematics (and "
        "the ground reaction), filters both with the same zero-lag low-pass, differentiates, runs "
        "inverse dynamics (and optionally static optimisation) and writes the loads.",
        epilog=ANALYZE_EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    analyze.add_argument("--model", required=True, metavar="MODEL",
                         help=f"a chain's JSON file (Chain.to_json) or a preset: {', '.join(PRESETS)}")
    analyze.add_argument("--body-mass", type=mass, default=75.0, metavar="KG", help="preset: body mass (default 75 kg)")
    analyze.add_argument("--height", type=stature, default=1.75, metavar="M", help="preset: height (default 1.75 m)")
    analyze.add_argument("--sex", choices=("male", "female"), default="male", help="preset: de Leva's table (default male)")
    analyze.add_argument("--side", choices=("right", "left"), default="right", help="preset: which limb (default right)")
    analyze.add_argument("--kinematics", required=True, metavar="PATH", help="the motion: .mot/.sto (OpenSim) or .csv")
    analyze.add_argument("--grf", metavar="PATH", help="the ground reaction: an OpenSim external-loads .mot")
    analyze.add_argument("--plate", action="append", type=_plate, metavar="PLATE=CONTACT",
                         help="route a force plate (1, r, or its prefix 1_ground_force_) to a contact; repeatable")
    analyze.add_argument("--cutoff", type=_cutoff, default=6.0, metavar="HZ",
                         help="low-pass cut-off for the kinematics, Hz, or 'none' (default 6)")
    analyze.add_argument("--grf-cutoff", type=_positive("cut-off", "Hz"), default=None, metavar="HZ",
                         help="low-pass cut-off for the ground reaction (default: the same as --cutoff)")
    analyze.add_argument("--muscles", choices=("static-optimization",), default=None,
                         help="estimate the muscle forces and include them in the joint forces")
    analyze.add_argument("--mapping", choices=("gait2392", "rajagopal2015"), default=None,
                         help="the OpenSim model family the coordinates follow (default: recognised from the columns)")
    analyze.add_argument("--angles", choices=("degrees", "radians"), default=None,
                         help="the angle unit (default: the file's inDegrees header, else radians)")
    analyze.add_argument("--hip-offset", type=float, nargs=2, default=None, metavar=("X", "Y"),
                         help="the hip centre in the pelvis frame, m (default: gait10dof18musc's, scaled)")
    analyze.add_argument("--threads", type=_count, default=None, metavar="N", help="worker threads (default: all cores)")
    analyze.add_argument("-o", "--output", required=True, metavar="PATH", help="where to write the loads (.sto, .mot or .csv)")
    analyze.add_argument("--plot", metavar="PATH", help="also write a PNG of the joint torques and the knee's forces")
    args = parser.parse_args(argv)
    if args.command == "analyze":
        def fail(message: str) -> NoReturn:
            print(f"jointload analyze: error: {message}", file=sys.stderr)
            raise SystemExit(2)

        return _analyze(args, fail)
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
