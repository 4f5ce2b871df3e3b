"""Range checks of the command-line options, run before any work starts: a bad value stops the
command through ``parser.error`` (usage line, exit status 2) with a message naming the option,
its value and the allowed range, in the units the user typed (degrees, rad/s)."""

import argparse
import math
from pathlib import Path

from .geometry import MAX_CANT
from .motor import MAX_MISALIGNMENT


def degree_pair(text: str) -> list[float]:
    """argparse type of ``DEG,DEG`` options: two numbers."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 2:
        raise argparse.ArgumentTypeError(f"expected DEG,DEG (two numbers), got {text!r}")
    return values


def check_arguments(parser: argparse.ArgumentParser, args) -> None:
    """Reject out-of-range options before any work starts (exit 2, naming the option)."""
    max_cant, max_phi = math.degrees(MAX_CANT), math.degrees(MAX_MISALIGNMENT)

    def within(option, value, low, high, unit):
        if not (math.isfinite(value) and low <= value <= high):
            parser.error(f"{option} {value:g}: allowed range [{low:g}, {high:g}] {unit}")

    def positive(option, value, unit=""):
        if not (math.isfinite(value) and value > 0):
            parser.error(f"{option} {value:g}: must be a finite number > 0 {unit}".rstrip())

    def attribute(name):
        return getattr(args, name, None)

    for name in ("cant1", "cant2"):
        value = attribute(name)
        if isinstance(value, float):
            within(f"--{name}", value, -max_cant, max_cant, "deg")
        elif isinstance(value, list):
            if not value:
                parser.error(f"--{name}: give at least one cant angle (comma-separated degrees)")
            for v in value:
                within(f"--{name}", v, -max_cant, max_cant, "deg")
    for name in ("phi1", "phi2"):
        if attribute(name) is not None:
            within(f"--{name}", attribute(name), -max_phi, max_phi, "deg")
    for name in ("theta1", "theta2"):
        if attribute(name) is not None and not math.isfinite(attribute(name)):
            parser.error(f"--{name} {attribute(name):g}: must be a finite angle in degrees")
    rtol = attribute("rtol")
    if rtol is not None and not (math.isfinite(rtol) and 0 < rtol < 1):
        parser.error(f"--rtol {rtol:g}: allowed range (0, 1)")
    draws = attribute("draws")
    if draws is not None:
        if args.command == "optimize" and (draws % 2 or draws < 4):
            parser.error(f"--draws {draws}: optimize needs an even number >= 4 (antithetic pairs)")
        if draws < 3:
            parser.error(f"--draws {draws}: need at least 3 draws for a 95 % ellipse")
        gradient = args.command == "optimize" or attribute("grad")
        if gradient and draws > 100 and draws % 100:
            parser.error(
                f"--draws {draws}: gradients run in blocks of 100 draws; give <= 100 or a "
                "multiple of 100"
            )
    if attribute("grad") and args.misaligned != "both":
        parser.error(f"--grad is implemented for --misaligned both, not {args.misaligned!r}")
    if args.command == "optimize":
        for option, value in (("--max-spin1", args.max_spin1), ("--max-spin2", args.max_spin2)):
            positive(option, value, "rad/s")
        positive("--learning-rate", args.learning_rate, "deg")
        if args.iterations < 1:
            parser.error(f"--iterations {args.iterations}: must be >= 1")
        from .optimize import SPIN_MODEL_STEP_DEG  # the spin model steps forward from start

        for value in args.start:
            within("--start", value, 0.0, max_cant - SPIN_MODEL_STEP_DEG, "deg")
    out = attribute("out")
    if out is not None and Path(out).exists() and not Path(out).is_dir():
        parser.error(f"--out {out}: exists and is not a folder")
