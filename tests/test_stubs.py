"""The .pyi stub of sensynth._core names exactly what the extension exports."""

import ast
import inspect
from pathlib import Path

import sensynth
from sensynth import _core


def _stub():
    path = Path(sensynth.__file__).parent / "_core.pyi"
    return ast.parse(path.read_text())


def test_stub_lists_every_export():
    tree = _stub()
    names = {n.name for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    names |= {
        n.target.id
        for n in tree.body
        if isinstance(n, ast.AnnAssign)
        and isinstance(n.target, ast.Name)
        and not n.target.id.startswith("_")
    }
    exported = {n for n in dir(_core) if not n.startswith("_")}
    assert exported == names


def test_stub_methods_exist():
    tree = _stub()
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            cls = getattr(_core, node.name)
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and item.name != "__init__":
                    assert hasattr(cls, item.name), f"{node.name}.{item.name}"
            public = {n for n, _ in inspect.getmembers(cls) if not n.startswith("_")}
            stubbed = {
                i.name if isinstance(i, (ast.FunctionDef, ast.ClassDef)) else i.target.id
                for i in node.body
                if isinstance(i, (ast.FunctionDef, ast.ClassDef))
                or (isinstance(i, ast.AnnAssign) and isinstance(i.target, ast.Name))
            }
            assert public <= stubbed, f"{node.name}: {public - stubbed}"
