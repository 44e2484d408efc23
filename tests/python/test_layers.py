"""The import graph of python/beltcore: layers, each importing only those below it
(docs/architecture.md). Read from the sources with ``ast``: every import counts, those
inside functions and ``TYPE_CHECKING`` blocks too."""

from __future__ import annotations

import ast
import graphlib
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "python" / "beltcore"

# Bottom to top. A module imports modules of its own layer or of a layer below it; the
# workflows import none of each other. The facade (__init__) stands above everything:
# it may import any module, and no module of the package imports it.
LAYERS = (
    ("base", {"_core", "errors", "version", "config", "files", "layouts", "starter", "reference"}),
    ("stages", {"layout", "simulation", "spectra", "acoustics", "belt_radiation"}),
    ("pipeline", {"pipeline", "cases"}),
    ("report", {"report", "advice"}),
    ("workflows", {"sweep", "validation", "compare", "identify"}),
    ("command line", {"cli"}),
    ("facade", {"__init__"}),
)
SIDE_BY_SIDE = {"workflows"}  # layers whose modules import none of each other


def unit_of(path: Path, root: Path) -> str:
    """The module a file belongs to: ``sweep`` for sweep.py, ``validation`` for every file
    of the validation package, ``__init__`` for the package's own __init__.py."""
    parts = path.relative_to(root).with_suffix("").parts
    return parts[0]


def _targets(node: ast.Import | ast.ImportFrom, package: tuple[str, ...], units: set[str]):
    """(unit imported, name imported from it or None) for one import statement."""
    if isinstance(node, ast.Import):
        for alias in node.names:
            parts = alias.name.split(".")
            if parts[0] == "beltcore":
                yield (parts[1] if len(parts) > 1 else "__init__"), None
        return
    if node.level:  # relative: from the file's own package
        base = list(package[: len(package) - node.level + 1])
        module = base + (node.module.split(".") if node.module else [])
    else:
        module = (node.module or "").split(".")
    if module[0] != "beltcore":
        return
    for alias in node.names:
        if len(module) > 1:
            yield module[1], alias.name
        elif alias.name in units:  # from beltcore import acoustics: the module itself
            yield alias.name, None
        else:  # from beltcore import __version__: the package's facade
            yield "__init__", alias.name


def import_edges(root: Path = PACKAGE) -> list[tuple[str, int, str, str, str | None]]:
    """Every import of a beltcore module in the package under root: (file, line, unit,
    unit imported, name imported from it or None)."""
    files = sorted(p for p in root.rglob("*.py") if "__pycache__" not in p.parts)
    units = {unit_of(p, root) for p in files} | {"_core"}
    edges = []
    for path in files:
        unit = unit_of(path, root)
        relative = path.relative_to(root).with_suffix("").parts
        package = ("beltcore", *relative[:-1])
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for target, name in _targets(node, package, units):
                    if target != unit:
                        edges.append(
                            (path.relative_to(root).as_posix(), node.lineno, unit, target, name)
                        )
    return edges


def violations(edges, layers=LAYERS) -> list[str]:
    """The edges that break the layering, one line each naming the edge; then any circle
    of imports."""
    level = {unit: i for i, (_, members) in enumerate(layers) for unit in members}
    name = {unit: layer for layer, members in layers for unit in members}
    out: dict[str, None] = {}  # in order, each line once
    for file, line, unit, target, imported in edges:
        where = f"{file}:{line}: {unit} -> {target}"
        if unit not in level or target not in level:
            missing = unit if unit not in level else target
            out[f"{where}: {missing} is in no layer"] = None
        elif level[target] > level[unit]:
            out[f"{where}: runs up from {name[unit]} to {name[target]}"] = None
        elif level[target] == level[unit] and name[unit] in SIDE_BY_SIDE:
            out[f"{where}: one of the {name[unit]} imports another"] = None
        private = imported is not None and imported.startswith("_") and not imported.endswith("__")
        if private and target != "__init__":
            out[f"{where}: imports the private name {imported}"] = None
    graph: dict[str, set[str]] = {}
    for _, _, unit, target, _ in edges:
        graph.setdefault(unit, set()).add(target)
    try:
        graphlib.TopologicalSorter(graph).prepare()
    except graphlib.CycleError as exc:
        out["circle of imports: " + " -> ".join(exc.args[1])] = None
    return list(out)


def test_no_import_runs_up_a_layer_or_between_workflows():
    edges = import_edges()
    assert len(edges) > 40  # the graph was read
    assert violations(edges) == []


def test_every_module_of_the_package_is_in_a_layer():
    layered = set().union(*(members for _, members in LAYERS))
    found = {unit_of(p, PACKAGE) for p in PACKAGE.rglob("*.py")}
    assert found - layered == set()


def test_the_check_names_each_kind_of_bad_edge(tmp_path):
    files = {
        "config.py": "from beltcore.layout import check_layout\n",
        "layout.py": "from beltcore import config, __version__\n",
        "sweep.py": "def f():\n    from beltcore.compare import _config_key\n",
        "compare.py": "import beltcore.sweep\n",
        "extra.py": "from beltcore import config\n",
    }
    for file, text in files.items():
        (tmp_path / file).write_text(text, encoding="utf-8")
    assert violations(import_edges(tmp_path)) == [
        "compare.py:1: compare -> sweep: one of the workflows imports another",
        "config.py:1: config -> layout: runs up from base to stages",
        "extra.py:1: extra -> config: extra is in no layer",
        "layout.py:1: layout -> __init__: runs up from stages to facade",
        "sweep.py:2: sweep -> compare: one of the workflows imports another",
        "sweep.py:2: sweep -> compare: imports the private name _config_key",
        "circle of imports: compare -> sweep -> compare",
    ]
