"""The figures of ``panel/README.md``: analytic wing limits, the Army-Navy Basic Finner against
the DREV free-flight data (``tests/data``), and the Eq. (21) spin cross-check of the shipped
tables.

    python benchmarks/panel_checks.py [--sections wing,anf,eq21]

About 1.5 min on 2 cores (the ANF table is built at every shot's Mach, as in
``tests/test_panel_anf.py``).
"""

import argparse
import csv
import math
from pathlib import Path

import numpy as np
import rocketjax_panel as rp
from rocketjax_panel.body_lift import body_alone_derivatives
from rocketjax_panel.geometry import PanelMesh
from rocketjax_panel.singularities import horseshoe_wash, inplane_wash

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "anf_dupuis1997_table8_6dof.csv"
D = 0.030  # m, the DREV range model


def rect_wing(c, b, nc, ns):
    """Flat rectangular wing, chord c, span b, nc x ns panels (the mesh of the kernel tests)."""
    s = np.linspace(-b / 2, b / 2, ns + 1)
    x = np.linspace(0, c, nc + 1)
    e1, x1 = np.meshgrid(s[:-1], x[:-1], indexing="ij")
    e2, _ = np.meshgrid(s[1:], x[:-1], indexing="ij")
    _, x2 = np.meshgrid(s[:-1], x[1:], indexing="ij")
    e1, e2, x1, x2 = (a.ravel() for a in (e1, e2, x1, x2))
    return PanelMesh(e1, e2, x1, x1, x2, x2, np.zeros(e1.size, int))


def wing_lift_slope(mesh, mach, area):
    if mach < 1:
        xc, sc, _, _ = mesh.vlm_points()
        a = horseshoe_wash(np.stack([xc, sc, 0 * sc], -1), [0, 0, 1], mesh, mach)
    else:
        a = inplane_wash(mesh.xc, mesh.sc, mesh, mach)
    dcp = np.linalg.solve(a, -np.ones(mesh.n))
    return np.sum(dcp * mesh.area) / area


def wing():
    print("## Rectangular wing, supersonic, 8 x 40 panels: C_L_alpha vs 4/beta (1 - 1/(2 beta A))")
    for mach, aspect in [(2.0, 2.0), (3.0, 1.0), (1.5, 2.0)]:
        beta = math.sqrt(mach * mach - 1)
        exact = 4 / beta * (1 - 1 / (2 * beta * aspect))
        cla = wing_lift_slope(rect_wing(1.0, aspect, 8, 40), mach, aspect)
        print(f"M {mach}, A {aspect}: {cla:.4f} vs {exact:.4f} ({100 * (cla / exact - 1):+.2f} %)")
    print("## A = 1000, 4 x 20 panels: the 2-D limits 2 pi/beta (M < 1) and 4/beta (M > 1)")
    for mach in (0.0, 0.6, 2.0):
        beta = math.sqrt(abs(1 - mach * mach))
        exact = 2 * math.pi / beta if mach < 1 else 4 / beta
        cla = wing_lift_slope(rect_wing(1.0, 1000.0, 4, 20), mach, 1000.0)
        print(f"M {mach}: {cla:.4f} vs {exact:.4f} ({100 * (cla / exact - 1):+.2f} %)")


def anf_rows():
    with open(DATA) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return [r for r in rows if 1.2 <= float(r["mach"]) <= 3.5]


def anf():
    rows = anf_rows()
    mach = np.array(sorted({float(r["mach"]) for r in rows}))
    area = math.pi * D * D / 4
    cfg = rp.basic_finner(D)
    tb = rp.build_table(
        cfg, mach, reference_area=area, reference_length=D, reference_station=5.5 * D,
        panel_density=2.0, progress=False,
    )  # fmt: skip
    xcp = rp.centre_of_pressure_station(tb) / D
    print("## ANF vs DREV Table VIII, shipped density 2 + Richardson (* = DBSQ < 0.5 deg^2)")
    print("| shot | M | C_Nα | C_X | x_cp (cal) | C_lp |")
    print("|---|---|---|---|---|---|")
    errs = {"cna": [], "cx": [], "xcp": [], "clp": []}
    cmq = {}
    for r in rows:
        m = float(r["mach"])
        i = int(np.searchsorted(mach, m))
        q = 0.7 * 101325.0 * m * m  # gamma p M^2 / 2 at 1 atm
        cx = float(tb.friction_coefficient(m, q) + tb.c_x0_pressure[i] + tb.c_x0_base[i])
        low_yaw = float(r["dbsq_deg2_O"]) < 0.5
        e_cna = tb.c_z_alpha[i] / float(r["cn_alpha_per_rad"]) - 1
        e_cx = cx / float(r["cx0"]) - 1
        e_xcp = xcp[i] - float(r["x_cp_cal_DERIVED"])
        e_clp = tb.m_x_omega[i] / float(r["clp_per_rad_M"]) - 1
        errs["cx"].append(e_cx)
        errs["clp"].append(e_clp)
        if not low_yaw:
            errs["cna"].append(e_cna)
            errs["xcp"].append(e_xcp)
        cmq.setdefault(m, (float(tb.m_y_omega[i]), float(r["cmq_plus_cmadot_M"])))
        print(
            f"| {r['shot']}{'*' if low_yaw else ''} | {m} | {100 * e_cna:+.1f} % | "
            f"{100 * e_cx:+.1f} % | {e_xcp:+.2f} | {100 * e_clp:+.1f} % |"
        )
    for k, v in errs.items():
        unit = "cal" if k == "xcp" else "%"
        scale = 1 if k == "xcp" else 100
        shots = "DBSQ >= 0.5" if k in ("cna", "xcp") else "all shots"
        print(f"{k}: {scale * min(v):+.2f} ... {scale * max(v):+.2f} {unit} ({shots})")
    # C_mq: Mach groups within 0.1 (as the test), medians
    ms = sorted(cmq)
    groups, cur = [], [ms[0]]
    for m in ms[1:]:
        if m - cur[0] < 0.1:
            cur.append(m)
        else:
            groups.append(cur)
            cur = [m]
    groups.append(cur)
    for g in groups:
        data = np.median([float(r["cmq_plus_cmadot_M"]) for r in rows if float(r["mach"]) in g])
        model = np.median([cmq[m][0] for m in g])
        print(f"C_mq group M {g[0]}-{g[-1]}: model {model:.0f} vs data median {data:.0f} "
              f"({100 * (model / data - 1):+.1f} %)")  # fmt: skip
    print("## ANF body alone (Woodward line doublets), C_N_alpha on pi d^2/4")
    for m in (1.8, 2.4, 3.3):
        c = body_alone_derivatives(
            cfg, m, reference_area=area, reference_length=D, reference_station=5.5 * D
        )
        print(f"M {m}: {c[0]:.3f}")


def eq21():
    """Eq. (21) with the shipped tables at the burnout speeds of the nominal flight."""
    from rocketjax import flight_summary as nominal
    from rocketjax.studies.paper import rocket as paper
    from rocketjax.studies.paper.study import paper_flight_mission

    full, stage2 = paper.paper_aero()
    mission = paper_flight_mission(cant1_deg=0.0, cant2_deg=0.0)
    flight = nominal.fly(mission)
    flight.check()
    events = {e["name"]: e for e in nominal.summarise(mission, flight)["events"]}
    lref = paper.PAPER_REFERENCE_LENGTH
    print("## Eq. (21) spin equilibrium, omega = -2 V m_xdelta delta / (m_xomega* l_ref)")
    for label, table, event, k, delta_deg, ref in [
        ("stage-1 burnout, delta1 = 0.5 deg", full, "stage 1 burnout", 0, 0.5, 26.27),
        ("stage-2 burnout, per 0.1 deg of delta2", stage2, "stage 2 burnout", 1, 0.1, 12.94),
    ]:
        e = events[event]
        mach = np.asarray(table.mach)
        mxd = np.interp(e["mach"], mach, np.asarray(table.m_x_delta)[:, k])
        mxw = np.interp(e["mach"], mach, np.asarray(table.m_x_omega))
        omega = -2 * e["speed_m_s"] * mxd * math.radians(delta_deg) / (mxw * lref)
        print(
            f"{label}: M {e['mach']:.2f}, V {e['speed_m_s']:.0f} m/s: {omega:.2f} rad/s "
            f"(paper max spin {ref})"
        )
    m1 = events["stage 1 burnout"]["mach"]
    mach = np.asarray(full.mach)
    ratio = np.interp(m1, mach, np.asarray(full.m_x_delta)[:, 1]) / np.interp(
        m1, mach, np.asarray(full.m_x_delta)[:, 0]
    )
    print(f"roll reversal at M {m1:.2f}: m_xdelta2 / m_xdelta1 = {ratio:.3f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sections", default="wing,anf,eq21")
    sections = parser.parse_args().sections.split(",")
    for name in sections:
        {"wing": wing, "anf": anf, "eq21": eq21}[name]()
