"""The paper study is a wing on the engine: no library module imports it."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "rocketjax"
#: Modules allowed to reach the study: the study itself, and the command line (its
#: ``reproduce`` and ``validate`` commands run it).
ALLOWED = ("studies", "cli.py", "__main__.py")


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    package = parts[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                module = ".".join(base + ((node.module,) if node.module else ()))
            else:
                module = node.module or ""
            yield module
            yield from (f"{module}.{alias.name}" for alias in node.names)


def test_no_library_module_imports_the_paper_study():
    offenders = []
    files = sorted(PACKAGE.rglob("*.py"))
    assert len(files) > 20  # the walk found the package
    for path in files:
        relative = path.relative_to(PACKAGE)
        if relative.parts[0] in ALLOWED:
            continue
        for module in _imports(path):
            if module.startswith("rocketjax.studies"):
                offenders.append(f"{relative}: imports {module}")
    assert not offenders, "\n".join(offenders)


def test_the_walk_sees_relative_imports():
    """The checker itself: a relative import of the study from a library module is caught."""
    probe = PACKAGE / "_import_graph_probe.py"
    probe.write_text("from .studies.paper import rocket\n")
    try:
        modules = list(_imports(probe))
    finally:
        probe.unlink()
    assert "rocketjax.studies.paper.rocket" in modules
