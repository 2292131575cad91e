"""The package's layers, read from the source: no import cycles, no import up a layer.

Every ``import`` and ``from ... import`` statement of every module counts, those
inside functions included (a lazy import still ties two modules together).
The layer order is written once, here: a module may import modules of its own
layer or of a lower one. Within a layer, the module graph must have no cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "pursuit_ocp"

#: Lowest first. A name is a subpackage or a top-level module of pursuit_ocp.
LAYERS = (
    ("errors", "version", "examples"),
    ("scenario",),
    ("model",),
    ("evaluation",),
    ("solvers",),
    ("planning",),
    ("mission",),
    ("bridge", "camera", "ros"),
    ("app",),
    ("sweeps", "compare"),
    ("plotting", "viewer"),
    ("testing",),
    ("cli",),
    ("__init__", "__main__"),
)
RANK = {name: i for i, names in enumerate(LAYERS) for name in names}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path) -> set[str]:
    """Absolute names of the pursuit_ocp modules (or packages) a file imports."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "pursuit_ocp"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "pursuit_ocp":
                continue
            found.add(target)
            # `from pkg import mod` imports the module pkg.mod when there is one
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                if _exists(sub):
                    found.add(sub)
    found.discard(name)
    return found


def _exists(module: str) -> bool:
    rel = Path(*module.split(".")[1:])
    return (PACKAGE / rel).with_suffix(".py").exists() or (PACKAGE / rel / "__init__.py").exists()


def layer_of(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1:
        return RANK["__init__"]
    if parts[1] not in RANK:
        raise AssertionError(f"{module}: not in any layer of tests/test_layers.py; add it there")
    return RANK[parts[1]]


def graph() -> dict[str, set[str]]:
    return {module_name(p): imported_modules(p) for p in sorted(PACKAGE.rglob("*.py"))}


def test_every_module_is_in_a_layer():
    for module in graph():
        layer_of(module)


def test_no_import_goes_up_a_layer():
    upward = sorted(
        f"{a} (layer {layer_of(a)}) imports {b} (layer {layer_of(b)})"
        for a, deps in graph().items()
        for b in deps
        if layer_of(b) > layer_of(a)
    )
    assert upward == []


def test_no_module_imports_a_package_root_above_it():
    """``from .. import x`` of the package root would import every layer."""
    offenders = sorted(
        f"{a} imports pursuit_ocp"
        for a, deps in graph().items()
        if "pursuit_ocp" in deps and layer_of(a) != RANK["__init__"]
    )
    assert offenders == []


def find_cycle(edges: dict[str, set[str]]):
    """One cycle of the graph as a list of nodes, or None (iterative depth-first search)."""
    colour, parent = {n: 0 for n in edges}, {}
    for root in edges:
        if colour[root]:
            continue
        stack = [(root, iter(sorted(edges[root])))]
        colour[root] = 1
        while stack:
            node, children = stack[-1]
            child = next(children, None)
            if child is None:
                colour[node] = 2
                stack.pop()
            elif colour.get(child, 2) == 1:
                cycle, n = [child], node
                while n != child:
                    cycle.append(n)
                    n = parent[n]
                return cycle[::-1]
            elif colour.get(child) == 0:
                parent[child], colour[child] = node, 1
                stack.append((child, iter(sorted(edges[child]))))
    return None


def test_no_import_cycles():
    edges = graph()
    # a package's __init__ that re-exports its modules is one node with them: count
    # only module -> module edges, with an __init__ importing its own modules allowed
    for name, deps in edges.items():
        edges[name] = {d for d in deps if d in edges and not d.startswith(name + ".")}
    assert find_cycle(edges) is None, f"import cycle: {' -> '.join(find_cycle(edges))}"


def test_the_cycle_finder_finds_cycles():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) in (
        ["a", "b", "c"],
        ["b", "c", "a"],
        ["c", "a", "b"],
    )
    assert find_cycle({"a": {"b"}, "b": set()}) is None


@pytest.mark.parametrize(
    "path", sorted(PACKAGE.rglob("__init__.py")), ids=lambda p: str(p.relative_to(PACKAGE))
)
def test_package_inits_only_re_export(path):
    """An ``__init__`` holds a docstring, imports, ``__all__`` and ``__version__``, nothing else."""
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            continue
        if isinstance(node, ast.Assign) and all(
            isinstance(t, ast.Name) and t.id in ("__all__", "__version__") for t in node.targets
        ):
            continue
        raise AssertionError(
            f"{path.relative_to(PACKAGE)}:{node.lineno}: "
            f"{type(node).__name__} in a package __init__"
        )
