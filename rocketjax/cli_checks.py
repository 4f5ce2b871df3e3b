"""Range checks of the command-line options, run before any work starts: a bad value stops the
command through ``parser.error`` (usage line, exit status 2) with a message naming the option,
its value and the allowed range, in the units the user typed (degrees, rad/s)."""

import argparse
import math
import os
from pathlib import Path

from .geometry import MAX_CANT
from .motor import MAX_MISALIGNMENT

#: Per-stage and per-fin-set options go up to this index (--cant1 ... --cant4).
MAX_INDEX = 4
#: Misalignment azimuths (--thetaK) are taken within two turns either way, deg: beyond, an angle
#: is a typing mistake (and far beyond, its sine and cosine lose every digit).
MAX_AZIMUTH_DEG = 720.0
#: --seed: jax.random.key takes a signed 64-bit integer; negative seeds are refused.
MAX_SEED = 2**63 - 1


def degree_list(text: str) -> list[float]:
    """argparse type of ``DEG,DEG,...`` options: one or more numbers."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if not values:
        raise argparse.ArgumentTypeError(f"expected DEG,DEG,... (numbers), got {text!r}")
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

    indices = range(1, MAX_INDEX + 1)
    for name in (f"cant{k}" for k in indices):
        value = attribute(name)
        if isinstance(value, float):
            within(f"--{name}", value, -max_cant, max_cant, "deg")
        elif isinstance(value, list):
            if not value:
                parser.error(f"--{name}: give at least one cant angle (comma-separated degrees)")
            for v in value:
                within(f"--{name}", v, -max_cant, max_cant, "deg")
    for name in (f"phi{k}" for k in indices):
        if attribute(name) is not None:
            within(f"--{name}", attribute(name), -max_phi, max_phi, "deg")
    for name in (f"theta{k}" for k in indices):
        value = attribute(name)
        if value is not None and not (math.isfinite(value) and abs(value) <= MAX_AZIMUTH_DEG):
            parser.error(
                f"--{name} {value:g}: must be a finite angle in degrees, allowed range "
                f"[{-MAX_AZIMUTH_DEG:g}, {MAX_AZIMUTH_DEG:g}] deg"
            )
    for name in (f"cant{k}" for k in indices):
        value = attribute(name)
        if isinstance(value, list) and len(set(value)) != len(value):
            repeated = next(v for v in value if value.count(v) > 1)
            parser.error(
                f"--{name} {','.join(f'{v:g}' for v in value)}: the cant {repeated:g} deg is "
                "given more than once (allowed: distinct values)"
            )
    seed = attribute("seed")
    if seed is not None and not 0 <= seed <= MAX_SEED:
        parser.error(f"--seed {seed}: allowed range [0, {MAX_SEED}] (a 64-bit integer)")
    max_failed = attribute("max_failed")
    if max_failed is not None and not (math.isfinite(max_failed) and 0 <= max_failed <= 1):
        parser.error(f"--max-failed {max_failed:g}: allowed range [0, 1] (a fraction of draws)")
    rtol = attribute("rtol")
    if rtol is not None and not (math.isfinite(rtol) and 0 < rtol < 1):
        parser.error(f"--rtol {rtol:g}: allowed range (0, 1)")
    controller = attribute("controller")
    if controller is not None and not (0 <= controller[0] <= 1 and 0 < controller[1] <= 1):
        parser.error(
            f"--controller {controller[0]:g},{controller[1]:g}: allowed: pcoeff in [0, 1], "
            "icoeff in (0, 1]"
        )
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
    if attribute("misaligned") == "both":
        args.misaligned = "all"
    outputs = attribute("outputs")
    if outputs is not None:
        from .montecarlo.outputs import OUTPUTS

        unknown = [o for o in outputs if o not in OUTPUTS]
        if unknown or not outputs or len(set(outputs)) != len(outputs):
            parser.error(
                f"--outputs {','.join(outputs)}: allowed: distinct names from {', '.join(OUTPUTS)}"
            )
        if "release" not in outputs:
            parser.error("--outputs: the release output is needed for the ellipse; add release")
    if args.command == "optimize":
        for k in indices:
            value = attribute(f"max_spin{k}")
            if value is not None:
                positive(f"--max-spin{k}", value, "rad/s")
        positive("--learning-rate", args.learning_rate, "deg")
        if args.iterations < 1:
            parser.error(f"--iterations {args.iterations}: must be >= 1")
        from .optimize import SPIN_MODEL_STEP_DEG  # the spin model steps forward from start

        for value in args.start or ():
            within("--start", value, 0.0, max_cant - SPIN_MODEL_STEP_DEG, "deg")
    out = attribute("out")
    # fly writes nothing to --out with --json
    nothing_written = attribute("json") and args.command == "fly"
    if out is not None and not nothing_written:
        problem = output_folder_problem(Path(out))
        if problem:
            parser.error(f"--out {out}: {problem}")


def output_folder_problem(path: Path) -> str | None:
    """Why files cannot be written in the folder ``path`` (created if missing), or ``None``:
    the path, or a part of it, is an existing file, or the nearest existing folder is not
    writable."""
    if path.exists() and not path.is_dir():
        return "exists and is not a folder"
    existing = path
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if existing.exists() and not existing.is_dir():
        return f"{existing} exists and is not a folder (allowed: a folder path)"
    if existing.exists() and not os.access(existing, os.W_OK | os.X_OK):
        return f"the folder {existing} is not writable"
    return None
