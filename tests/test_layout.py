"""The package's layout: no import cycles inside g4g_torch, and a cheap top-level import."""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "g4g_torch"


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _resolve(mod: str, level: int, here: str, is_pkg: bool) -> str:
    if level == 0:
        return mod
    base = here.split(".") if is_pkg else here.split(".")[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([mod] if mod else []))


def import_graph():
    """{module: set of g4g_torch modules it imports} from the source (function-level imports too)."""
    modules = {_module_name(p): p for p in PKG.rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        is_pkg = path.name == "__init__.py"
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(node.module or "", node.level, name, is_pkg)
                targets = [base] + [f"{base}.{a.name}" for a in node.names]
            for t in targets:
                if t in modules and t != name:
                    deps.add(t)
        graph[name] = deps
    return graph


def find_cycle(graph):
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for d in sorted(graph.get(n, ())):
            if state.get(d) == 1:
                return stack[stack.index(d):] + [d]
            if d not in state:
                c = visit(d)
                if c:
                    return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            c = visit(n)
            if c:
                return c
    return None


def test_no_import_cycle_inside_the_package():
    graph = import_graph()
    assert len(graph) > 20
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_flat_modules_are_gone():
    """Only the package's __init__ lives at the top; every module belongs to a subpackage."""
    assert sorted(p.name for p in PKG.glob("*.py")) == ["__init__.py"]


@pytest.mark.parametrize("stmt,forbidden", [
    ("import g4g_torch", ("torch", "pytorch_kinematics", "mujoco", "trimesh")),
    ("import g4g_torch.cli.main; g4g_torch.cli.main.build_parser()", ("torch", "pytorch_kinematics", "mujoco")),
])
def test_cheap_imports_do_not_pull_heavy_packages(stmt, forbidden):
    code = f"import sys; {stmt}; print(','.join(m for m in {forbidden!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "", f"{stmt!r} imported {out}"


def test_lazy_names_resolve():
    import g4g_torch

    assert g4g_torch.GraspSolverCfg().ibr.T == 10
    assert "mug" in g4g_torch.BUILTIN_OBJECTS
    with pytest.raises(AttributeError):
        g4g_torch.no_such_name


#: the subpackages from the top layer down: a module may import only from its own subpackage
#: and those after it
LAYERS = ["cli", "viz", "data", "sim", "solver", "game", "optim", "objects", "hand", "util"]


def test_subpackages_import_only_downwards():
    graph = import_graph()
    rank = {name: i for i, name in enumerate(LAYERS)}

    def layer(mod):
        parts = mod.split(".")
        return parts[1] if len(parts) > 1 else None  # None: the top-level package

    assert set(rank) == {layer(m) for m in graph if layer(m)}, "LAYERS must list every subpackage"
    up = [(m, d) for m, deps in graph.items() for d in deps
          if layer(m) and layer(d) and rank[layer(d)] < rank[layer(m)]]
    assert up == [], "imports pointing up the layers: " + ", ".join(f"{m} -> {d}" for m, d in up)
