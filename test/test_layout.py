"""The house: layers as folders, no upward import, no import circle, short modules, a test file
for every module of the core (issue "The house")."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "mobmanip_planner"
CORE = PACKAGE / "core"
TESTS = Path(__file__).resolve().parent
#: the core's layers, lowest first; a module may import its own layer and those below
LAYERS = ["base", "model", "law", "obstacles", "world", "sensing", "sim", "planning", "io"]
#: modules on top of the layers, lowest first
TOP = ["assemble", "runner", "batch", "gain_search"]


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path) -> set[str]:
    """The package modules that ``path`` imports (absolute names), at any depth in the file."""
    tree = ast.parse(path.read_text())
    here = module_name(path).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("mobmanip_planner"):
                submodules = {f"{target}.{alias.name}" for alias in node.names}
                found.update(submodules)
                if node.module is not None:  # ``from . import x`` imports x, not the package
                    found.add(target)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("mobmanip_planner"))
    modules = {module_name(p) for p in PACKAGE.rglob("*.py")}
    found = {name for name in found if name in modules}
    # ``from .x import y`` where y is not a module: the name resolves to x
    return found - {module_name(path)}


def rank(module: str) -> tuple[int, int] | None:
    parts = module.split(".")
    if parts[:2] != ["mobmanip_planner", "core"] or len(parts) < 3:
        return None
    if parts[2] in LAYERS:
        return (0, LAYERS.index(parts[2]))
    if parts[2] in TOP:
        return (1, TOP.index(parts[2]))
    return (0, -1)  # core/__init__


CORE_FILES = sorted(p for p in CORE.rglob("*.py"))


@pytest.mark.parametrize("path", CORE_FILES, ids=lambda p: str(p.relative_to(CORE)))
def test_no_module_imports_a_higher_layer(path):
    me = rank(module_name(path))
    for other in imports_of(path):
        theirs = rank(other)
        assert theirs is not None, f"{path.name} imports {other}, outside the core"
        assert theirs <= me, f"{module_name(path)} imports the higher {other}"


def test_no_import_circle():
    graph = {module_name(p): imports_of(p) for p in PACKAGE.rglob("*.py")}
    state: dict[str, int] = {}

    def visit(node, trail):
        state[node] = 1
        for nxt in graph.get(node, ()):
            if state.get(nxt) == 1:
                raise AssertionError("import circle: " + " -> ".join(trail + [node, nxt]))
            if nxt not in state:
                visit(nxt, trail + [node])
        state[node] = 2

    for node in graph:
        if node not in state:
            visit(node, [])


@pytest.mark.parametrize("path", sorted(PACKAGE.rglob("*.py")), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_source_file_over_500_lines(path):
    assert len(path.read_text().splitlines()) <= 500


def test_every_core_module_has_its_test_file():
    modules = [p.stem for p in CORE_FILES if p.name != "__init__.py"]
    missing = sorted(m for m in modules if not (TESTS / f"test_{m}.py").exists())
    assert not missing, f"core modules without test/test_<module>.py: {missing}"
