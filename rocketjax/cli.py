"""Command-line interface: ``rocketjax validate | fly | dispersion | sweep | reproduce``."""

import argparse
import json
import sys
import time

import numpy as np

from .cli_checks import check_arguments, degree_pair


def _use_all_cores():
    """One JAX CPU device per core, so batched work is spread over all of them (must run before
    JAX starts its backend; a user's own XLA_FLAGS device count wins)."""
    import os

    import jax

    if "xla_force_host_platform_device_count" not in os.environ.get("XLA_FLAGS", ""):
        jax.config.update("jax_num_cpu_devices", os.cpu_count() or 1)


def _json_safe(value):
    """Non-finite floats become null (strict JSON); -0.0 prints as 0.0."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if isinstance(value, float | np.floating):
        return float(value) + 0.0 if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def _print_json(obj) -> None:
    json.dump(_json_safe(obj), sys.stdout, allow_nan=False)
    sys.stdout.write("\n")


def _validate(args) -> int:
    import jax

    from . import paper
    from .flight import SolverOptions, simulate

    ts = np.round(np.arange(0.0, 2.0 + 1e-9, 0.01), 10)
    options = SolverOptions(solver=args.solver, rtol=args.rtol, atol=args.rtol)
    fly = jax.jit(lambda mission: simulate(mission, ts, options))
    mission = paper.validation_mission()
    start = time.perf_counter()
    flight = jax.block_until_ready(fly(mission))
    cold = time.perf_counter() - start
    start = time.perf_counter()
    flight = jax.block_until_ready(fly(mission))
    warm = time.perf_counter() - start
    flight.check()
    if args.json:
        out = {
            "t": ts.tolist(),
            "mass": np.asarray(flight.mass).tolist(),
            "position_G": np.asarray(flight.position_G).tolist(),
            "velocity_G": np.asarray(flight.velocity_G).tolist(),
            "omega_b": np.asarray(flight.omega_b).tolist(),
            "solver": {
                "name": args.solver,
                "rtol": args.rtol,
                "status": "success",
                "steps": int(flight.num_steps),
                "compile_and_run_s": cold,
                "run_s": warm,
            },
        }
        _print_json(out)
        return 0
    p, v, w = (np.asarray(x)[-1] for x in (flight.position_G, flight.velocity_G, flight.omega_b))
    print("Sect. 2.3.2 validation case: 70 kg, 20 kg grain, 20 kN for 2.0 s, vertical launch,")
    print("no aerodynamics, 10 N body-fixed lateral force at the initial centre of mass.")
    print(
        f"solver {args.solver} rtol {args.rtol:g}: {int(flight.num_steps)} steps; "
        f"compile+run {cold:.2f} s, run {warm * 1e3:.2f} ms"
    )
    print(
        f"t = 2.0 s: mass {float(flight.mass[-1]):.3f} kg, altitude {-p[2]:.3f} m, "
        f"lateral x_G {p[0]:.4f} m"
    )
    print(
        f"  velocity_G [{v[0]:.4f}, {v[1]:.4f}, {v[2]:.4f}] m/s, "
        f"omega_b [{w[0]:.5f}, {w[1]:.5f}, {w[2]:.5f}] rad/s"
    )
    return 0


def _fly(args) -> int:
    from pathlib import Path

    from . import nominal
    from .flight import SolverOptions

    mission = nominal.paper_flight_mission(
        args.cant1, args.cant2, args.phi1, args.theta1, args.phi2, args.theta2
    )
    options = SolverOptions(solver=args.solver, rtol=args.rtol, atol=args.rtol)
    start = time.perf_counter()
    flight = nominal.fly(mission, options)
    elapsed = time.perf_counter() - start
    summary = nominal.summarise(mission, flight)
    summary["solver"].update(name=args.solver, rtol=args.rtol, wall_time_s=elapsed)
    summary["inputs"] = {
        f"{name}_deg": getattr(args, name)
        for name in ("cant1", "cant2", "phi1", "theta1", "phi2", "theta2")
    }
    if args.json:
        _print_json(summary)
        if summary["solver"]["status"] != "success":
            print(f"rocketjax fly: solver status {summary['solver']['status']}", file=sys.stderr)
            return 1
        return 0
    flight.check()
    from .plots import plot_flight

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    label = (
        f"δ1 {args.cant1:g}°, δ2 {args.cant2:g}°, φ1 {args.phi1:g}°, θ1 {args.theta1:g}°, "
        f"φ2 {args.phi2:g}°, θ2 {args.theta2:g}°"
    )
    png = plot_flight({label: flight}, out / "flight.png", title="rocketjax fly: paper rocket")
    r = summary["release"]
    print(f"paper rocket, {label}")
    print(f"{'event':<22} {'t (s)':>7} {'speed (m/s)':>12} {'Mach':>6} {'altitude (m)':>13}")
    for e in summary["events"]:
        print(
            f"{e['name']:<22} {e['t_s']:7.2f} {e['speed_m_s']:12.1f} {e['mach']:6.2f} "
            f"{e['altitude_m']:13.1f}"
        )
    print(
        f"release at {r['t_s']:.1f} s: x_G {r['x_m'] / 1e3:.3f} km, y_G {r['y_m'] / 1e3:.3f} km, "
        f"altitude {r['altitude_m'] / 1e3:.3f} km"
    )
    spins = ", ".join(f"{k} {v:.2f} rad/s" for k, v in summary["max_spin_rad_s"].items())
    print(f"max |spin|: {spins}")
    print(
        f"solver {args.solver} rtol {args.rtol:g}: {summary['solver']['steps']} steps, "
        f"{elapsed:.2f} s (compile included); plots: {png}"
    )
    return 0


def _degrees_list(text):
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"expected comma-separated degrees, got {text!r}") from (
            error
        )


def _batch_options(args):
    from .batch import BatchOptions
    from .flight import SolverOptions

    return BatchOptions(
        solver=SolverOptions(solver=args.solver, rtol=args.rtol, atol=args.rtol, max_steps=50_000),
        progress=not args.json,
    )


def _area_gradient(args, mission) -> dict:
    """d(ellipse area)/d(cant) in km²/deg by reverse-mode AD, on the same draws."""
    import jax

    from .batch import BatchOptions
    from .gradients import area_and_gradient_per_degree
    from .sampling import draw, paper_distribution

    distribution = paper_distribution(mission.rocket.num_stages)
    draws = draw(jax.random.key(args.seed), args.draws, distribution)
    options = BatchOptions(
        solver=_batch_options(args).solver, block_size=min(args.draws, 100), progress=False
    )
    area, grad, _ = area_and_gradient_per_degree(
        mission, [args.cant1, args.cant2], draws, distribution, options
    )
    return {
        "area_km2_per_deg": {"cant1": float(grad[0]), "cant2": float(grad[1])},
        "area_km2": float(area),
        "note": "exact derivative of the reported statistic on the same draws, including its "
        "ripple in the cant angles",
    }


def _dispersion(args) -> int:
    from pathlib import Path

    from . import paper
    from .study import run_dispersion

    mission = paper.paper_mission()
    start = time.perf_counter()
    outputs, cells = run_dispersion(
        mission,
        [[args.cant1, args.cant2]],
        args.draws,
        args.seed,
        args.misaligned,
        options=_batch_options(args),
    )
    elapsed = time.perf_counter() - start
    result = {
        "inputs": {
            "cant1_deg": args.cant1,
            "cant2_deg": args.cant2,
            "draws": args.draws,
            "seed": args.seed,
            "misaligned": args.misaligned,
            "solver": args.solver,
            "rtol": args.rtol,
        },
        **cells[0],
    }
    if args.grad:
        result["grad"] = _area_gradient(args, mission)
    if args.json:
        _print_json(result)
        return 0
    from .plots import plot_release_points

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    label = f"δ1 {args.cant1:g}°, δ2 {args.cant2:g}°, misaligned: {args.misaligned}"
    png = plot_release_points({label: (outputs, 0)}, out / "dispersion.png")
    e = result["ellipse"]
    print(
        f"paper rocket, {label}: {result['n']} draws (seed {args.seed}), {result['failed']} failed"
    )
    print(
        f"95 % ellipse: area {e['area_km2']:.2f} km², centre ({e['center_m'][0] / 1e3:.3f}, "
        f"{e['center_m'][1] / 1e3:.3f}) km, semi-axes {e['semi_axes_m'][0] / 1e3:.3f} x "
        f"{e['semi_axes_m'][1] / 1e3:.3f} km at {e['angle_deg']:.1f}°"
    )
    print(
        f"mean release altitude {result['release_mean_altitude_m'] / 1e3:.3f} km; mean max "
        f"spin {result['max_spin_rad_s']['burn1']:.2f} / "
        f"{result['max_spin_rad_s']['burn2']:.2f} rad/s (burn 1 / burn 2)"
    )
    print(f"{elapsed:.1f} s (compile included); plot: {png}")
    if "grad" in result:
        g = result["grad"]["area_km2_per_deg"]
        print(
            f"d area / d δ1 = {g['cant1']:.2f} km²/deg, d area / d δ2 = {g['cant2']:.2f} km²/deg "
            "(exact derivative of this statistic, ripple included)"
        )
    return 0


def _sweep(args) -> int:
    import itertools

    from . import paper
    from .study import run_dispersion

    grid = list(itertools.product(args.cant1, args.cant2))
    start = time.perf_counter()
    _, cells = run_dispersion(
        paper.paper_mission(), grid, args.draws, args.seed, options=_batch_options(args)
    )
    elapsed = time.perf_counter() - start
    rows = [
        dict(cell, cant1_deg=c1, cant2_deg=c2) for (c1, c2), cell in zip(grid, cells, strict=True)
    ]
    if args.json:
        _print_json(
            {
                "draws": args.draws,
                "seed": args.seed,
                "cant1_deg": args.cant1,
                "cant2_deg": args.cant2,
                "cells": rows,
                "wall_time_s": elapsed,
            }
        )
        return 0
    reference = rows[0]["ellipse"]["area_km2"]
    print(f"{len(grid)} cells x {args.draws} draws, batched: {elapsed:.1f} s (compile included)")
    print("norm. = area / area of the first cell")
    print(
        f"{'δ1 (°)':>7} {'δ2 (°)':>7} {'area km²':>9} {'norm.':>6} {'alt. km':>8} "
        f"{'ω1 rad/s':>9} {'ω2 rad/s':>9} {'failed':>6}"
    )
    for row in rows:
        print(
            f"{row['cant1_deg']:7.2f} {row['cant2_deg']:7.2f} "
            f"{row['ellipse']['area_km2']:9.2f} {row['ellipse']['area_km2'] / reference:6.3f} "
            f"{row['release_mean_altitude_m'] / 1e3:8.3f} "
            f"{row['max_spin_rad_s']['burn1']:9.2f} {row['max_spin_rad_s']['burn2']:9.2f} "
            f"{row['failed']:6d}"
        )
    return 0


def _optimize(args) -> int:
    from . import paper
    from .batch import BatchOptions
    from .flight import SolverOptions
    from .optimize import optimize_cant

    log = (lambda *a, **k: print(*a, file=sys.stderr, **k)) if args.json else print
    options = BatchOptions(
        solver=SolverOptions(solver=args.solver, rtol=args.rtol, atol=args.rtol, max_steps=50_000),
        block_size=min(args.draws, 100),
        progress=False,
    )
    try:
        result = optimize_cant(
            paper.paper_mission(),
            args.start,
            (args.max_spin1, args.max_spin2),
            args.draws,
            args.seed,
            args.iterations,
            args.learning_rate,
            options=options,
            log=log,
        )
    except RuntimeError as error:
        print(f"rocketjax optimize: {error}", file=sys.stderr)
        return 1
    if args.json:
        _print_json({k: v for k, v in result.items() if k != "path"} | {"path": result["path"]})
        return 0
    print(
        f"best: δ1 {result['cant1_deg']:.4f}°, δ2 {result['cant2_deg']:.4f}°, area "
        f"{result['area_km2']:.2f} km², max spin {result['max_spin_rad_s']['burn1']:.2f} / "
        f"{result['max_spin_rad_s']['burn2']:.2f} rad/s (iteration {result['best_iteration']})"
    )
    return 0


def _reproduce(args) -> int:
    from .report import reproduce

    reproduce(args.out, quick=args.quick, draws=args.draws, seed=args.seed)
    return 0


EXPLICIT_SOLVERS = ["tsit5", "dopri5", "dopri8"]
SOLVERS = [*EXPLICIT_SOLVERS, "kvaerno5"]
CANT_RANGE = "|cant| <= 10"


def _add_solver_arguments(parser, rtol, solvers=SOLVERS):
    parser.add_argument(
        "--solver",
        default="tsit5",
        choices=solvers,
        help="integrator (default tsit5"
        + ("; kvaerno5: the stiff ESDIRK, slower)" if "kvaerno5" in solvers else ")"),
    )
    parser.add_argument(
        "--rtol",
        type=float,
        default=rtol,
        help=f"relative = absolute tolerance of the adaptive step, in (0, 1) (default {rtol:g})",
    )


def _add_batch_arguments(parser, draws_help="Monte Carlo draws, >= 3 (default 100)"):
    parser.add_argument("--draws", type=int, default=100, help=draws_help)
    parser.add_argument(
        "--seed", type=int, default=0, help="jax.random seed of the draws (default 0)"
    )
    parser.add_argument(
        "--json", action="store_true", help="print one JSON object on stdout (no plots)"
    )


def _add_per_stage_arguments(parser, name, what, default=0.0, metavar="DEG"):
    """``--{name}1``, ``--{name}2``: one float per stage; ``what`` gives the meaning and unit."""
    for k in (1, 2):
        parser.add_argument(
            f"--{name}{k}",
            type=float,
            default=default,
            metavar=metavar,
            help=f"stage-{k} {what} (default {default:g})",
        )


def _add_cant_arguments(parser):
    _add_per_stage_arguments(parser, "cant", f"fin cant, degrees, {CANT_RANGE}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rocketjax",
        description="JAX 6-DOF simulator of multi-stage solid sounding rockets (SI units).",
    )
    commands = parser.add_subparsers(dest="command", required=True)

    def command(name, handler, **kwargs):
        sub = commands.add_parser(name, **kwargs)
        sub.set_defaults(handler=handler, subparser=sub)
        return sub

    validate = command(
        "validate", _validate, help="run the paper's Sect. 2.3.2 dynamics validation case"
    )
    validate.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    _add_solver_arguments(validate, rtol=1e-10)

    fly = command(
        "fly",
        _fly,
        help="fly the paper rocket with the panel-method tables",
        description="One flight of the paper rocket. Without --json: a readable summary and "
        "one PNG figure (altitude, downrange and lateral position, speed, spin rate vs time) "
        "in --out.",
    )
    _add_cant_arguments(fly)
    _add_per_stage_arguments(fly, "phi", "thrust misalignment angle, degrees, |phi| <= 10")
    _add_per_stage_arguments(fly, "theta", "misalignment azimuth, degrees")
    fly.add_argument(
        "--json", action="store_true", help="print one JSON object on stdout (no plots)"
    )
    fly.add_argument("--out", default="out", help="folder for the PNG figure (default ./out)")
    _add_solver_arguments(fly, rtol=1e-8)

    disp = command("dispersion", _dispersion, help="Monte Carlo dispersion of one cant cell")
    _add_cant_arguments(disp)
    _add_batch_arguments(disp)
    _add_solver_arguments(disp, rtol=3e-5)
    disp.add_argument(
        "--misaligned",
        default="both",
        choices=["both", "1", "2"],
        help="which stages' thrust is misaligned (default both)",
    )
    disp.add_argument("--out", default="out", help="folder for the PNG (default ./out)")
    disp.add_argument(
        "--grad",
        action="store_true",
        help="add d(area)/d(cant1, cant2) in km²/deg (reverse-mode AD; draws <= 100 or a "
        "multiple of 100)",
    )

    opt = command(
        "optimize",
        _optimize,
        help="gradient-based cant tuning under spin limits",
        description="Minimise the 95 % ellipse area over (cant1, cant2) with optax Adam, under "
        "the mean max spin limits. Runs on one CPU device (reverse mode does not go through "
        "the multi-device batch). With --json the per-iteration log goes to stderr.",
    )
    _add_batch_arguments(
        opt, "draws of the smooth objective, even, >= 4; <= 100 or a multiple of 100 (default 100)"
    )
    _add_solver_arguments(opt, rtol=1e-6, solvers=EXPLICIT_SOLVERS)
    _add_per_stage_arguments(
        opt, "max-spin", "limit on the mean max spin in its burn, rad/s, > 0", 26.0, "RAD_S"
    )
    opt.add_argument(
        "--start",
        type=degree_pair,
        default="0.3,0.05",
        metavar="DEG,DEG",
        help="starting (cant1, cant2), degrees, each in [0, 9.95] (default 0.3,0.05)",
    )
    opt.add_argument(
        "--iterations", type=int, default=30, help="Adam iterations, >= 1 (default 30)"
    )
    opt.add_argument(
        "--learning-rate",
        type=float,
        default=0.01,
        metavar="DEG",
        help="Adam step size, degrees, > 0 (default 0.01)",
    )

    paper_grid = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
    sweep = command("sweep", _sweep, help="dispersion over a cant grid in one batched call")
    _add_batch_arguments(sweep)
    _add_solver_arguments(sweep, rtol=3e-5)
    for k in (1, 2):
        sweep.add_argument(
            f"--cant{k}",
            type=_degrees_list,
            default=paper_grid,
            metavar="LIST",
            help=f"comma-separated stage-{k} cants, degrees, {CANT_RANGE} (default 0,0.1,...,0.5)",
        )

    rep = command("reproduce", _reproduce, help="the paper's Sect. 3 study -> Markdown report")
    rep.add_argument(
        "--quick", action="store_true", help="reduced run for CI: 20 draws, a 3x3 cant grid"
    )
    rep.add_argument("--out", default="out/report", help="output folder (default out/report)")
    rep.add_argument(
        "--draws", type=int, default=None, help="override the draw count (100; --quick: 20)"
    )
    rep.add_argument("--seed", type=int, default=0, help="jax.random seed (default 0)")
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    check_arguments(args.subparser, args)
    if args.command in ("dispersion", "sweep", "reproduce"):
        _use_all_cores()
    return args.handler(args)


if __name__ == "__main__":
    raise SystemExit(main())
