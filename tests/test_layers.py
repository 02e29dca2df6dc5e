"""The house rules, checked on the source (so a lazy import inside a function counts too):

* the layers import one way only: codec/ imports neither muscles/ nor editor/; muscles/ imports no Qt and
  not editor/;
* no import cycles among the project's modules;
* no module over 600 lines, no folder holding more than 16 modules directly.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("codec", "muscles", "editor")
FORBIDDEN = {
    "codec": ("muscles", "editor", "PySide6", "pyvistaqt", "vtk", "pyvista", "superqt", "pyqtgraph"),
    "muscles": ("editor", "PySide6", "pyvistaqt", "superqt", "pyqtgraph", "qtpy"),
}
MAX_LINES = 600
MAX_MODULES_PER_FOLDER = 16


def _imports(path: Path):
    """(line, module, names) of every absolute import in the file."""
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name, ()
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.lineno, node.module, tuple(a.name for a in node.names)


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _sources() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def import_graph() -> dict[str, set[str]]:
    """Module -> the project modules it imports (``from pkg import mod`` counts as importing pkg.mod)."""
    modules = {_module_name(p): p for p in _sources()}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        deps = graph.setdefault(name, set())
        for _line, mod, names in _imports(path):
            targets = [f"{mod}.{n}" for n in names if f"{mod}.{n}" in modules] or [mod]
            deps.update(t for t in targets if t in modules and t != name)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle (a list of modules, first == last), or None."""
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                return path[path.index(dep):] + [dep]
            if dep not in state and (found := visit(dep)):
                return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_layer_imports(package):
    bad = []
    for path in sorted((ROOT / package).rglob("*.py")):
        for line, name, _names in _imports(path):
            if name.split(".")[0] in FORBIDDEN[package]:
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    assert not bad, "\n".join(bad)


def test_no_import_cycles():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_modules_stay_small():
    sizes = {p: len(p.read_text().splitlines()) for p in _sources()}
    long = [f"{p.relative_to(ROOT)}: {n} lines" for p, n in sizes.items() if n > MAX_LINES]
    assert not long, f"modules over {MAX_LINES} lines (split them along their seams):\n" + "\n".join(long)


def test_folders_stay_small():
    folders = {p.parent for p in _sources()}
    counts = {f: len(list(f.glob("*.py"))) for f in sorted(folders)}
    crowded = [f"{f.relative_to(ROOT)}: {n} modules" for f, n in counts.items() if n > MAX_MODULES_PER_FOLDER]
    assert not crowded, f"folders with over {MAX_MODULES_PER_FOLDER} modules:\n" + "\n".join(crowded)


def test_deformer_subclasses_use_its_public_hooks_only():
    """A subclass of Deformer overrides public methods (`muscle_contributions`, `point_share`, `deform`), never
    a private one: the base class may change those freely."""
    from muscles.deform import Deformer
    from muscles.photo.deform import PhotoDeformer

    for cls in (PhotoDeformer,):
        assert issubclass(cls, Deformer)
        private = [n for n in vars(cls) if n.startswith("_") and not n.startswith("__") and hasattr(Deformer, n)]
        assert not private, f"{cls.__name__} overrides private Deformer methods: {private}"


def test_the_docs_module_map_matches_the_tree():
    """docs/architecture.md's module tables are generated from the tree (tools/module_map.py)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("module_map", ROOT / "tools" / "module_map.py")
    mm = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mm)
    text = mm.DOC.read_text()
    assert mm.rewrite(text) == text, "docs/architecture.md's module map is stale: run python tools/module_map.py"
    for pkg in PACKAGES:
        for p in (ROOT / pkg).rglob("*.py"):
            if p.name != "__init__.py":
                assert f"| `{p.name}` |" in text, f"{p.relative_to(ROOT)} is missing from the module map"
