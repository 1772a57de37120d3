"""hmp's own import graph (every ``import`` in every module, function-local ones included): no circles,
and the layers of DESIGN §1 (the env knows no agent; only hmp.sumo and hmp.replay touch SUMO)."""

from __future__ import annotations

import ast
from pathlib import Path

import hmp

ROOT = Path(hmp.__file__).resolve().parent


def _modules() -> dict[str, tuple[Path, bool]]:
    mods = {}
    for f in ROOT.rglob("*.py"):
        parts = ["hmp", *f.relative_to(ROOT).with_suffix("").parts]
        pkg = parts[-1] == "__init__"
        mods[".".join(parts[:-1] if pkg else parts)] = (f, pkg)
    return mods


def import_graph() -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """(module -> the hmp modules it imports, module -> every top-level package it imports)."""
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    external: dict[str, set[str]] = {m: set() for m in mods}
    for m, (f, pkg) in mods.items():
        here = m.split(".") if pkg else m.split(".")[:-1]
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    base = ".".join(here[:len(here) - node.level + 1] + ([base] if base else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            else:
                continue
            for t in targets:
                external[m].add(t.split(".")[0])
                while t and t not in mods:
                    t = t.rpartition(".")[0]
                if t and t != m:
                    graph[m].add(t)
    return graph, external


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_checker_finds_a_circle():
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_hmp_has_no_import_circle():
    graph, _ = import_graph()
    assert "hmp.cli" in graph and "hmp.experiments.profile" in graph  # the graph covers the package
    assert circles(graph) == []


def test_layers():
    graph, external = import_graph()
    agents = ("hmp.rl", "hmp.options", "hmp.hrl", "hmp.baselines", "hmp.experiments", "hmp.analysis")
    for m, deps in graph.items():
        if m.startswith("hmp.env"):
            assert not [d for d in deps if d.startswith(agents)], f"{m} imports an agent package"
        if not m.startswith(("hmp.sumo", "hmp.replay")):
            assert not {"libsumo", "traci"} & external[m], f"{m} imports SUMO"
