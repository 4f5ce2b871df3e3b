"""Command line: ``python -m rocketjax_panel build-paper --out rocketjax/data``.

Builds the two tables of the paper's rocket (full stack, reference station 2.65 m; stage 2
alone, 1.75 m) on the default Mach grid, writes ``paper_full_stack.npz``,
``paper_stage2.npz`` and the Fig. 5-like ``paper_tables.png`` (plus one PNG per table).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from .examples import PAPER_REFERENCE_AREA, PAPER_REFERENCE_LENGTH, paper_full_stack, paper_stage2
from .tables import build_table, plot_tables, save_table

#: default Mach grid: 0.1 ... 4.0, 40 points, denser through the transonic band
DEFAULT_MACH = np.unique(
    np.round(
        np.concatenate(
            [np.arange(0.1, 0.85, 0.05), np.arange(0.85, 1.2, 0.05), np.arange(1.2, 4.01, 0.1)]
        ),
        6,
    )
)


def build_paper(
    out: Path,
    *,
    panel_density: float = 2.0,
    station_full=2.65,
    station_s2=1.75,
    fin_variants=False,
):
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    jobs = [
        (paper_full_stack(), station_full, "paper_full_stack"),
        (paper_stage2(), station_s2, "paper_stage2"),
    ]
    if fin_variants:  # the fin-size study of Sect. 3.2.4: stage-1 fins scaled about their TE
        for scale in (0.75, 1.25):
            name = f"paper_full_stack_fins{int(round(scale * 100)):03d}"
            jobs.append((paper_full_stack(stage1_fin_scale=scale), station_full, name))
    for cfg, xr, name in jobs:
        tb = build_table(
            cfg,
            DEFAULT_MACH,
            reference_area=PAPER_REFERENCE_AREA,
            reference_length=PAPER_REFERENCE_LENGTH,
            reference_station=xr,
            panel_density=panel_density,
            progress=True,
        )
        save_table(out / f"{name}.npz", tb)
        plot_tables(tb, out / f"{name}.png")
        if name == "paper_full_stack":
            plot_tables(tb, out / "paper_tables.png", title="paper full stack (Fig. 5-like)")
    print(f"built paper tables in {time.time() - t0:.1f} s -> {out}")


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m rocketjax_panel")
    sub = p.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("build-paper", help="build the paper rocket's two tables")
    b.add_argument("--out", type=Path, default=Path("rocketjax/data"))
    b.add_argument("--panel-density", type=float, default=2.0)
    b.add_argument("--station-full", type=float, default=2.65, help="moment ref., full stack (m)")
    b.add_argument("--station-stage2", type=float, default=1.75, help="moment ref., stage 2 (m)")
    b.add_argument(
        "--fin-variants",
        action="store_true",
        help="also build the full stack with stage-1 fins scaled by 0.75 and 1.25 (Sect. 3.2.4)",
    )
    a = p.parse_args(argv)
    if a.cmd == "build-paper":
        build_paper(
            a.out,
            panel_density=a.panel_density,
            station_full=a.station_full,
            station_s2=a.station_stage2,
            fin_variants=a.fin_variants,
        )


if __name__ == "__main__":
    main()
