"""The design's boundaries, read from the import statements (no module is imported).

* a reference must not reuse what it verifies: ``reference_fem`` imports nothing from ``ancf``, and
  ``ancf`` nothing from ``reference_fem`` nor any FEniCS/MPI library;
* the scene schema (``scene``) belongs to neither solver and imports neither, nor the studies;
* the studies' runner never imports dolfinx (cases run in their own processes);
* no package has an import cycle (lazy imports inside functions count too: a cycle is a cycle).
"""
import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
FENICS = ("dolfinx", "ufl", "basix", "ffcx", "petsc4py", "slepc4py", "mpi4py", "gmsh")


def module_name(path: pathlib.Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: pathlib.Path, package: str | None = None):
    """Every module an import statement of ``path`` names (relative imports resolved in ``package``)."""
    if package is None:
        package = module_name(path) if path.name == "__init__.py" else module_name(path).rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            yield base
            yield from (f"{base}.{alias.name}" for alias in node.names)


def sources(package: str):
    return sorted((ROOT / package.replace(".", "/")).rglob("*.py"))


def offending(package: str, forbidden: tuple) -> list:
    return [(module_name(path), name) for path in sources(package) for name in imported_modules(path)
            if any(name == f or name.startswith(f + ".") for f in forbidden)]


@pytest.mark.parametrize("package, forbidden", [
    ("reference_fem", ("ancf", "studies", "benchmarks")),
    ("ancf", ("reference_fem", "studies", "benchmarks") + FENICS),
    ("scene", ("ancf", "reference_fem", "studies", "benchmarks") + FENICS),
    ("studies.runner", ("reference_fem", "benchmarks") + tuple(f for f in FENICS if f != "mpi4py")),
])
def test_a_package_imports_nothing_across_its_boundary(package, forbidden):
    assert len(sources(package)) >= 3
    assert offending(package, forbidden) == []


def internal_graph(package: str) -> dict:
    modules = {module_name(p): p for p in sources(package)}
    graph = {}
    for name, path in modules.items():
        graph[name] = {m for m in imported_modules(path) if m in modules and m != name}
    return graph


def cycles(graph: dict) -> list:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))
    for v in graph:
        if v not in index:
            visit(v)
    return found


@pytest.mark.parametrize("package", ["ancf", "reference_fem", "scene", "studies", "benchmarks"])
def test_no_package_has_an_import_cycle(package):
    graph = internal_graph(package)
    # a package's __init__ re-exporting its modules is not a cycle of the modules themselves
    graph = {m: {d for d in deps if d != package} for m, deps in graph.items()}
    assert cycles(graph) == []


def test_the_checks_see_a_forbidden_import_and_a_cycle(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from ancf import beam\nimport ancf.statics\nfrom .. import model\n")
    names = list(imported_modules(bad, package="reference_fem.sub"))
    assert "ancf.beam" in names and "ancf.statics" in names and "reference_fem.model" in names
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
