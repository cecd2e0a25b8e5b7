"""The shipped type stubs are generated from the compiled module (scripts/gen_stubs.sh,
pybind11-stubgen), not written by hand. This checks they are current: every public
name and method of the module is declared in the stub, and the stub declares nothing
the module lacks (compared structurally, not as text, so a different stub-generator
version does not fail the check)."""
import ast
import pathlib

import stridemap._core as core

STUB = pathlib.Path(__file__).resolve().parents[2] / "python" / "stridemap" / "_core.pyi"


def _stub_names():
    tree = ast.parse(STUB.read_text())
    top, members = set(), {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            top.add(node.name)
            members[node.name] = {n.name for n in node.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))}
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            top.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            top.add(node.target.id)
        elif isinstance(node, ast.Assign):
            top.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return top, members


def test_stub_declares_exactly_the_module():
    top, members = _stub_names()
    public = {n for n in dir(core) if not n.startswith("_")}
    assert public - top == set(), "names missing from _core.pyi: run scripts/gen_stubs.sh"
    assert (top - {"__all__"}) - public == set(), "stale names in _core.pyi: run scripts/gen_stubs.sh"
    for name, methods in members.items():
        cls = getattr(core, name)
        own = {n for n, v in vars(cls).items() if not n.startswith("__") and callable(v) and not isinstance(v, property)}
        assert own <= methods | {n for n in own if n.startswith("_")}, (name, own - methods)
