"""The installed wheel holds every package of the source tree (a package missing from
``pyproject.toml`` would import from a checkout but not from an installation)."""

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_every_package_folder_is_listed_in_pyproject():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(config["packages"])
    found = {
        ".".join(path.parent.relative_to(ROOT).parts)
        for path in (ROOT / "rocketjax").rglob("__init__.py")
    }
    assert "rocketjax.montecarlo" in found  # the walk sees the tree
    missing = sorted(found - listed)
    assert not missing, f"packages not in pyproject.toml [tool.setuptools] packages: {missing}"
    assert "rocketjax_panel" in listed and config["package-dir"]["rocketjax_panel"] == "panel"


def test_the_shipped_paper_rocket_file_is_the_example():
    shipped = ROOT / "rocketjax" / "data" / "rockets" / "paper.toml"
    assert shipped.read_bytes() == (ROOT / "examples" / "paper.toml").read_bytes()
