"""A reference must not reuse what it verifies: reference_fem imports nothing
from ancf but the scene schema (scene)."""
import ast
import pathlib

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "reference_fem"


def imported_modules(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module
            yield from (f"{node.module}.{alias.name}" for alias in node.names if node.module == "ancf")


def test_reference_imports_only_the_scene_schema_from_ancf():
    modules = sorted(PACKAGE.glob("*.py"))
    assert len(modules) >= 10
    offending = [(m.name, name) for m in modules for name in imported_modules(m)
                 if (name == "ancf" or name.startswith("ancf.")) and name != "scene"]
    assert offending == []


def test_the_import_check_sees_a_forbidden_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from ancf import beam\nimport ancf.statics\nfrom scene import load_scene\n")
    names = list(imported_modules(bad))
    assert "ancf.beam" in names and "ancf.statics" in names
