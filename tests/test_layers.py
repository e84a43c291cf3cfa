"""The package's layers: no module imports from a layer above its own, and no two
modules import each other (directly or through others), lazy imports inside
functions included.

The order, lowest first, is :data:`LAYERS`; the architecture section of the README
explains it.  The test reads every import statement of every module with :mod:`ast`,
so it sees imports that never run in the suite.
"""
import ast
import os

import pytest

ROOT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "hbgear")

# lowest first: a module may import from its own layer and the layers before it
LAYERS = [
    ("base", ["hbgear._backend", "hbgear._lapack", "hbgear.defaults", "hbgear.errors", "hbgear._memory",
              "hbgear._validate"]),
    ("model", ["hbgear.model", "hbgear.metrics"]),
    ("plots", ["hbgear.plots"]),      # draws arrays and result objects; imports no engine
    ("numerics", ["hbgear.solve", "hbgear.continuation"]),
    ("timedomain", ["hbgear.timedomain"]),
    ("hb", ["hbgear.hb"]),
    ("shooting", ["hbgear.shooting"]),
    ("frc", ["hbgear.frc"]),
    ("loci", ["hbgear.loci"]),     # two-parameter curves of bifurcations: uses shooting, hb, frc
    ("maps", ["hbgear.maps"]),
    ("interface", ["hbgear", "hbgear.__main__", "hbgear.cli", "hbgear.report"]),
]


def _modules():
    """``{dotted name: path}`` of every module of the package."""
    out = {}
    for dirpath, _, files in os.walk(ROOT):
        for f in files:
            if f.endswith(".py"):
                path = os.path.join(dirpath, f)
                rel = os.path.relpath(path, os.path.dirname(ROOT))[:-3].replace(os.sep, ".")
                out[rel[:-len(".__init__")] if rel.endswith(".__init__") else rel] = path
    return out


MODULES = _modules()


def _imports(name, path):
    """The hbgear modules that ``name`` imports anywhere in its source: ``[(target, line)]``.
    ``from pkg import sub`` counts as an import of ``pkg.sub`` when that is a module."""
    is_pkg = path.endswith("__init__.py")
    package = name if is_pkg else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(open(path).read(), path)):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names if a.name.split(".")[0] == "hbgear"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != "hbgear":
                continue
            subs = [f"{mod}.{a.name}" for a in node.names if f"{mod}.{a.name}" in MODULES]
            out += [(s, node.lineno) for s in subs]
            if len(subs) < len(node.names):
                out.append((mod, node.lineno))
    return out


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def layer_of(name):
    best = None
    for k, (_, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if (name == p or name.startswith(p + ".")) and (best is None or len(p) > best[1]):
                best = (k, len(p))
    return None if best is None else best[0]


def test_every_module_has_a_layer():
    assert len(MODULES) > 50 and sum(len(t) for t in GRAPH.values()) > 150   # the walk sees them
    assert ("hbgear.shooting.tracer", 17) in [(t, 17) for t, _ in GRAPH["hbgear.shooting.cpnf"]]
    assert [m for m in MODULES if layer_of(m) is None] == []


def test_no_module_imports_from_a_higher_layer():
    bad = []
    for name, targets in GRAPH.items():
        for target, line in targets:
            if layer_of(target) > layer_of(name):
                bad.append(f"{name}:{line} imports {target} "
                           f"({LAYERS[layer_of(name)][0]} -> {LAYERS[layer_of(target)][0]})")
    assert bad == []


def _cycles(graph):
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w, _ in graph.get(v, []):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    assert _cycles(GRAPH) == []


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": [("b", 1)], "b": [("c", 1)], "c": [("a", 1)], "d": [("a", 1)]}
    assert _cycles(graph) == [["a", "b", "c"]]


@pytest.mark.parametrize("source, target", [("hbgear.timedomain.integrate", "hbgear.hb.aft"),
                                            ("hbgear.model.system", "hbgear.plots"),
                                            ("hbgear.frc.points", "hbgear.maps")])
def test_an_upward_import_would_be_caught(source, target):
    assert layer_of(target) > layer_of(source)
