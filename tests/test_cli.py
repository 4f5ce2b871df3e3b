"""The command-line interface, run as a user would (a subprocess)."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rocketjax import cli
from rocketjax.io.provenance import KEYS


def test_validate_json():
    out = subprocess.run(
        [sys.executable, "-m", "rocketjax", "validate", "--json"],
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
    )
    data = json.loads(out.stdout)
    t = np.asarray(data["t"])
    assert t.size == 201 and t[0] == 0.0 and abs(t[-1] - 2.0) < 1e-12
    np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-12)
    assert np.asarray(data["position_G"]).shape == (201, 3)
    assert np.asarray(data["velocity_G"]).shape == (201, 3)
    assert np.asarray(data["omega_b"]).shape == (201, 3)
    mass = np.asarray(data["mass"])
    np.testing.assert_allclose(mass[[0, -1]], [70.0, 50.0])
    assert np.all(np.diff(mass) < 0)
    speed = np.linalg.norm(np.asarray(data["velocity_G"])[-1])
    # rocket equation: 2000 ln(1.4) - 9.8 * 2 ≈ 653.3 m/s (the lateral load changes it little)
    assert abs(speed - 653.3) < 1.0
    assert data["solver"]["status"] == "success"


def _json_command(*args):
    out = subprocess.run(
        [sys.executable, "-m", "rocketjax", *args],
        capture_output=True,
        text=True,
        check=True,
        timeout=900,
    )
    return json.loads(out.stdout)


def test_fly_json_has_the_documented_keys():
    data = _json_command(
        "fly", "--cant1", "0.5", "--cant2", "0.1", "--controller", "0.4,0.3", "--json"
    )
    assert set(data["release"]) == {"t_s", "x_m", "y_m", "altitude_m"}
    assert set(data["max_spin_rad_s"]) == {"burn1", "burn2"}
    names = [e["name"] for e in data["events"]]
    assert names[0] == "stage 1 ignition" and names[-1] == "release"
    for event in data["events"]:
        assert set(event) == {"name", "t_s", "speed_m_s", "mach", "altitude_m"}
    assert data["solver"]["status"] == "success"
    assert 20.0 < data["max_spin_rad_s"]["burn1"] < 30.0  # Table 2: 25.86 rad/s
    assert tuple(data["provenance"]) == KEYS and data["provenance"]["solver"]["rtol"] == 1e-8
    # the flight's own options, as flown
    assert (data["provenance"]["solver"]["pcoeff"], data["provenance"]["solver"]["icoeff"]) == (
        0.4,
        0.3,
    )


def test_dispersion_json_has_the_documented_keys():
    data = _json_command(
        "dispersion", "--draws", "4", "--cant1", "0.2", "--json", "--outputs", "release,apogee"
    )
    keys = {"n", "failed", "ellipse", "release_mean_altitude_m", "outputs", "ellipses"}
    assert keys <= set(data)
    assert {"area_km2", "center_m", "semi_axes_m", "angle_deg"} <= set(data["ellipse"])
    assert set(data["ellipses"]) == {"95%", "1sigma", "2sigma", "3sigma"}
    assert set(data["outputs"]) == {"release", "apogee"}
    assert {"mean", "std", "quantiles"} <= set(data["outputs"]["apogee"]["altitude_m"])
    assert data["n"] == 4 and data["failed"] == 0
    # the 95 % ellipse of the summary is the release output's own
    release = data["outputs"]["release"]["position_m"]["ellipses"]["95%"]
    assert release["area_km2"] == data["ellipse"]["area_km2"]
    provenance = data["provenance"]
    assert tuple(provenance) == KEYS
    assert provenance["draws"] == 4 and provenance["seed"] == 0 and provenance["block_size"] == 4
    assert provenance["solver"] == {
        "name": "tsit5",
        "rtol": 3e-5,
        "atol": 3e-5,
        "max_steps": 50_000,
        "fixed_step_s": None,
        "frame": "non_rolling",
        "pcoeff": 0.4,
        "icoeff": 0.3,
        "coast_solver": "bosh3",
    }
    assert provenance["rocket_sha256"] == data["inputs"]["rocket"]["sha256"]
    assert [t["file"] for t in provenance["aero_tables"]] == [
        "paper_full_stack.npz",
        "paper_stage2.npz",
    ]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["dispersion", "--cant1", "100"], r"--cant1 100: allowed range \[-10, 10\] deg"),
        (["dispersion", "--cant2", "nan"], r"--cant2 nan: allowed range"),
        (["sweep", "--cant1", "0,12"], r"--cant1 12: allowed range"),
        (["sweep", "--cant2", ","], r"--cant2: give at least one cant angle"),
        (["fly", "--phi1", "30"], r"--phi1 30: allowed range \[-10, 10\] deg"),
        (["fly", "--theta2", "inf"], r"--theta2 inf: must be a finite angle"),
        (["fly", "--rtol", "0"], r"--rtol 0: allowed range \(0, 1\)"),
        (["fly", "--controller", "0.4"], r"--controller '0.4': expected two numbers"),
        (["dispersion", "--controller", "1.5,0.3"], r"--controller 1.5,0.3: allowed: pcoeff"),
        (["sweep", "--controller", "0.4,0"], r"--controller 0.4,0: allowed: pcoeff"),
        (["dispersion", "--draws", "2"], r"--draws 2: need at least 3 draws"),
        (["optimize", "--draws", "9"], r"--draws 9: optimize needs an even number"),
        (["optimize", "--draws", "150"], r"--draws 150: gradients run in blocks of 100"),
        (["dispersion", "--outputs", "release,apogeee"], r"--outputs release,apogeee: allowed"),
        (["dispersion", "--outputs", "apogee"], r"--outputs: the release output is needed"),
        (["dispersion", "--cant3", "0.1"], r"--cant3: this rocket has 2 fin sets"),
        (["fly", "--phi3", "0.1"], r"--phi3: this rocket has 2 stages"),
        (["optimize", "--max-spin1", "-1"], r"--max-spin1 -1: must be a finite number > 0"),
        (["optimize", "--iterations", "0"], r"--iterations 0: must be >= 1"),
        (["optimize", "--start", "0.5"], r"--start 0.5: this rocket has 2 fin sets"),
        (["optimize", "--start", "abc,1"], r"--start: expected DEG,DEG,... .*got 'abc,1'"),
        (["optimize", "--start", "0.5,10"], r"--start 10: allowed range \[0, 9.95\] deg"),
        (["optimize", "--draws", "2"], r"--draws 2: optimize needs an even number >= 4"),
        (["reproduce", "--draws", "0"], r"--draws 0: need at least 3"),
    ],
)
def test_bad_options_exit_2_naming_the_option(argv, message, capsys):
    # checked before any JAX work starts: argparse's usage line, exit status 2, no traceback
    with pytest.raises(SystemExit) as exit_info:
        cli.main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"usage: rocketjax {argv[0]}")
    assert re.search(message, err), err


@pytest.mark.parametrize(
    "argv",
    [
        ["fly", "--cant1", "-9.9", "--cant2=-10", "--theta1", "-720", "--phi2", "-10"],
        ["sweep", "--cant1=-10,10", "--cant2", "0", "--draws", "3"],
        ["dispersion", "--grad", "--draws", "200", "--rtol", "0.5"],
        ["optimize", "--start", "9.95,0", "--draws", "4", "--max-spin1", "0.1"],
        ["reproduce", "--quick", "--draws", "3"],
    ],
)
def test_valid_edge_values_are_accepted(argv):
    parser = cli.build_parser()
    args = parser.parse_args(argv)
    cli.check_arguments(args.subparser, args)  # raises SystemExit if it rejects


def test_out_must_be_a_folder(tmp_path, capsys):
    path = tmp_path / "file"
    path.write_text("")
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["fly", "--out", str(path)])
    assert exit_info.value.code == 2
    assert "exists and is not a folder" in capsys.readouterr().err


def test_json_output_is_strict():
    # NaN/inf are not JSON: they are written as null; -0.0 as 0.0
    data = {"a": float("nan"), "b": [np.float64(-0.0), np.inf], "c": np.int64(3)}
    assert json.dumps(cli._json_safe(data), allow_nan=False) == (
        '{"a": null, "b": [0.0, null], "c": 3}'
    )


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
DRAWS = 20  # the example dispersions: the checks are of the output's structure


@pytest.mark.slow
@pytest.mark.parametrize(
    "name, stages", [("single_stage", 1), ("single_stage_curve_wind", 1), ("three_stage", 3)]
)
def test_example_rockets_fly_and_disperse_from_the_cli(name, stages):
    rocket = str(EXAMPLES / f"{name}.toml")
    flight = _json_command("fly", "--rocket", rocket, "--json")
    assert flight["solver"]["status"] == "success"
    assert len(flight["max_spin_rad_s"]) == stages
    release = flight["release"]
    assert all(np.isfinite(release[k]) for k in ("t_s", "x_m", "y_m", "altitude_m"))
    assert release["altitude_m"] > 1_000.0 and flight["min_altitude_m"] >= 0.0
    # every falling body lands somewhere after the release point
    assert len(flight["impacts"]) == stages
    for impact in flight["impacts"]:
        assert impact["t_s"] > release["t_s"] or impact["body"].endswith("(spent)")
    data = _json_command("dispersion", "--rocket", rocket, "--draws", str(DRAWS), "--json")
    assert data["n"] == DRAWS and data["failed"] == 0
    # per body: the impact ellipse; per source: the release ellipse alone, and all together
    assert [i["body"] for i in data["impacts"]] == [i["body"] for i in flight["impacts"]]
    for impact in data["impacts"]:
        assert impact["impacted"] == DRAWS and impact["ellipse"]["area_km2"] > 0
        assert len(impact["ellipse"]["center_m"]) == 2
    sources = [s["name"] for s in data["inputs"]["uncertainty"]]
    assert set(data["error_budget"]) == {"all", *sources}
    # the variant "all" is the dispersion itself (the same draws in the same call)
    assert data["error_budget"]["all"]["area_km2"] == data["ellipse"]["area_km2"]
    assert all(entry["area_km2"] >= 0 for entry in data["error_budget"].values())
    assert np.isfinite(data["ellipse"]["area_km2"]) and data["ellipse"]["area_km2"] > 0
    assert len(data["max_spin_rad_s"]) == stages
    # the file's own uncertainty sources were drawn (not the paper's default misalignment)
    names = [source["name"] for source in data["inputs"]["uncertainty"]]
    assert len(names) >= 2
    assert data["inputs"]["rocket"]["sha256"] and data["inputs"]["rocket"]["name"]


@pytest.mark.slow
def test_optimize_works_on_a_rocket_with_one_fin_set():
    data = _json_command(
        "optimize",
        "--rocket",
        str(EXAMPLES / "single_stage.toml"),
        "--draws",
        "4",
        "--iterations",
        "2",
        "--start",
        "0.2",
        "--json",
    )
    assert len(data["cant_deg"]) == 1 and np.isfinite(data["area_km2"])
    assert set(data["max_spin_rad_s"]) == {"burn1"}


@pytest.mark.slow
def test_fly_reports_the_ground_impact_instead_of_a_release_underground():
    """φ1 = φ2 = 10°: the rocket turns over and hits the ground before the release time."""
    data = _json_command("fly", "--phi1", "10", "--phi2", "10", "--theta2", "90", "--json")
    assert data["solver"]["status"] == "success"
    assert data["release"]["status"] == "impacted before release"
    assert data["release"]["altitude_m"] is None
    # every falling body: the spent stage 1 and the stage 2 that never left the stack
    booster, top = data["impacts"]
    for impact in (booster, top):
        assert set(impact) == {"body", "t_s", "x_m", "y_m", "speed_m_s", "with_stack"}
        assert 0 < impact["t_s"] < 100 and impact["speed_m_s"] > 0
    assert booster["body"] == "stage 1 (spent)" and not booster["with_stack"]
    # stage 2 came down with the stack before its ignition: the stack's impact is its own
    assert top["with_stack"] and top["t_s"] == data["events"][-1]["t_s"]
    # the spent booster lands after it left the tumbling stack (which of the two lands first
    # depends on the tumble: here the booster is flung upward, ω × r, and lands later)
    (separation,) = [e for e in data["events"] if e["name"] == "stage 1 separation"]
    assert booster["t_s"] > separation["t_s"]
    # the flight ends at ground contact (the event's tolerance is 1 m)
    assert data["min_altitude_m"] >= -1.0
    assert data["events"][-1]["name"] == "ground impact"


@pytest.mark.slow
def test_dispersion_files_carry_every_draw_and_parse_back(tmp_path):
    """``dispersion --out``: the CSV has one row per draw; the KML, parsed back, places each
    body's impact points where the WGS84 conversion of an independent code (pymap3d) puts the
    CSV's ground-frame points."""
    import csv
    import xml.etree.ElementTree as ET

    import pymap3d

    out = tmp_path / "run"
    rocket = EXAMPLES / "single_stage_curve_wind.toml"
    code = cli.main(["dispersion", "--rocket", str(rocket), "--draws", "8", "--out", str(out)])
    assert code == 0
    lines = [x for x in (out / "draws.csv").read_text().splitlines() if not x.startswith("#")]
    rows = list(csv.DictReader(lines))
    assert len(rows) == 8
    body = "calisto (released)"
    points = np.array([[float(r[f"{body} impact_position_m_{k}"]) for k in (0, 1)] for r in rows])
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    root = ET.parse(out / "impacts.kml").getroot()
    marks = {
        m.find("k:name", ns).text: m.find(".//k:coordinates", ns).text
        for m in root.iter("{http://www.opengis.net/kml/2.2}Placemark")
    }
    site = (32.990254, -106.974998, 1400.0)  # the file's [environment.site]
    for i, (north, east) in enumerate(points):
        lon, lat = (float(v) for v in marks[f"{body} impact draw {i}"].split(",")[:2])
        lat_ref, lon_ref, _ = pymap3d.ned2geodetic(north, east, 0.0, *site)
        # KML carries the coordinates to ~1e-9 deg (0.1 mm)
        np.testing.assert_allclose([lat, lon], [lat_ref, lon_ref], atol=1e-8)
    assert f"{body} impact 95%" in marks and "release 95%" in marks
    for name in ("impacts.geojson", "impacts.png", "dispersion.png"):
        assert (out / name).stat().st_size > 0


@pytest.mark.parametrize("command", ["fly", "dispersion", "sweep", "optimize", "validate"])
def test_controller_option_reaches_the_solver_options(command):
    args = cli.build_parser().parse_args([command, "--rtol", "3e-4", "--controller", "0.4,0.3"])
    options = cli._solver_options(args)
    assert (options.rtol, options.atol, options.pcoeff, options.icoeff) == (3e-4, 3e-4, 0.4, 0.3)
    if command not in ("dispersion", "sweep"):  # those default to the batch's settings (below)
        default = cli._solver_options(cli.build_parser().parse_args([command]))
        assert (default.pcoeff, default.icoeff, default.coast_solver) == (0.0, 1.0, None)


def test_batched_commands_default_to_the_batch_solver_settings():
    from rocketjax.montecarlo.batch import BatchOptions

    expected = BatchOptions().solver
    for command in ("dispersion", "sweep"):
        options = cli._solver_options(cli.build_parser().parse_args([command]), max_steps=50_000)
        assert options == expected, (command, options, expected)


@pytest.mark.parametrize("command", ["fly", "dispersion", "sweep", "optimize", "validate"])
def test_coast_solver_option_reaches_the_solver_options(command):
    parse = cli.build_parser().parse_args
    options = cli._solver_options(parse([command, "--coast-solver", "dopri5"]))
    assert (options.solver, options.coast_solver) == ("tsit5", "dopri5")
    assert cli._solver_options(parse([command, "--coast-solver", "same"])).coast_solver is None
