"""hmp's layers (issue 29): no import cycle between its sub-packages, and no two modules of one name.

The module graph (every ``import`` at any depth, function-local ones included) is
:func:`test_import_graph.import_graph`; here each module stands for its layer: its sub-package
(``hmp.env``, ``hmp.sumo``, ``hmp.rl``, ``hmp.options``, ``hmp.hrl``, ``hmp.baselines``, ``hmp.reference``,
``hmp.experiments``, ``hmp.analysis``, ``hmp.replay``, ``hmp.cli``), or itself for a top-level module
(``hmp.config``, ``hmp.files``, ...). An import cycle between two layers is a back-arrow: the code that
one layer needs from a higher one belongs in the lower one.
"""

from __future__ import annotations

from collections import Counter

import pytest

from test_import_graph import ROOT, circles, import_graph

# file name -> why two modules may share it (they hold the same kind of thing); empty: no exception
SHARED_NAMES: dict[str, str] = {}


def layer(module: str) -> str:
    """``hmp.env.scenario`` -> ``hmp.env``; ``hmp.config`` -> ``hmp.config``; ``hmp`` -> ``hmp``."""
    return ".".join(module.split(".")[:2])


def layer_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for m, deps in graph.items():
        out.setdefault(layer(m), set()).update(layer(d) for d in deps if layer(d) != layer(m))
    for deps in list(out.values()):
        for d in deps:
            out.setdefault(d, set())
    return out


def cycle_through(graph: dict[str, set[str]], start: str, members: set[str]) -> list[str]:
    """The shortest cycle from ``start`` within ``members`` (a strongly connected set), as ``[start, ..., start]``."""
    paths = {start: [start]}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v] & members):
                if w == start:
                    return paths[v] + [start]
                if w not in paths:
                    paths[w] = paths[v] + [w]
                    nxt.append(w)
        frontier = nxt
    raise AssertionError(f"{sorted(members)} is not strongly connected: no cycle from {start} back to it")


def layer_cycles(graph: dict[str, set[str]]) -> list[str]:
    """Every layer's shortest cycle, each written once from its smallest layer: ``"a -> b -> a"``."""
    g = layer_graph(graph)
    found = set()
    for component in circles(g):
        for start in component:
            cycle = cycle_through(g, start, set(component))[:-1]
            i = cycle.index(min(cycle))
            cycle = cycle[i:] + cycle[:i]
            found.add(" -> ".join(cycle + cycle[:1]))
    return sorted(found)


def test_the_checker_names_a_layer_cycle():
    graph = {"hmp.analysis.drivers": {"hmp.experiments.rundir"}, "hmp.experiments.rundir": set(),
             "hmp.experiments.commands": {"hmp.analysis.table"}, "hmp.analysis.table": set(),
             "hmp.config": set(), "hmp.env.scenario": {"hmp.config"}}
    assert layer_cycles(graph) == ["hmp.analysis -> hmp.experiments -> hmp.analysis"]
    graph["hmp.experiments.rundir"] = {"hmp.bench"}
    graph["hmp.bench"] = {"hmp.experiments.commands"}
    assert layer_cycles(graph) == ["hmp.analysis -> hmp.experiments -> hmp.analysis",
                                   "hmp.bench -> hmp.experiments -> hmp.bench"]
    graph["hmp.experiments.rundir"] = set()
    del graph["hmp.analysis.drivers"]
    assert layer_cycles(graph) == []


def test_the_cycle_search_names_a_set_that_is_no_cycle():
    """The search's own failure path: a set of layers that is not strongly connected is an AssertionError
    that names it (not a crash of the checker)."""
    graph = {"hmp.a": {"hmp.b"}, "hmp.b": set()}
    with pytest.raises(AssertionError, match=r"\['hmp.a', 'hmp.b'\] is not strongly connected: no cycle from hmp.a"):
        cycle_through(graph, "hmp.a", {"hmp.a", "hmp.b"})
    assert cycle_through({"hmp.a": {"hmp.b"}, "hmp.b": {"hmp.a"}}, "hmp.a", {"hmp.a", "hmp.b"}) == [
        "hmp.a", "hmp.b", "hmp.a"]


def test_no_import_cycle_between_layers():
    graph, _ = import_graph()
    layers = layer_graph(graph)
    assert {"hmp.env", "hmp.sumo", "hmp.hrl", "hmp.experiments", "hmp.analysis", "hmp.cli"} <= set(layers)
    found = layer_cycles(graph)
    assert not found, "import cycles between hmp's layers:\n" + "\n".join(found)


def test_module_names_are_unique():
    names = Counter(f.name for f in ROOT.rglob("*.py") if f.name != "__init__.py")
    shared = {n: sorted(str(f.relative_to(ROOT.parent)) for f in ROOT.rglob(n))
              for n, k in names.items() if k > 1 and n not in SHARED_NAMES}
    assert not shared, ("modules that share a file name (rename one for what it holds, or allow it in "
                        "SHARED_NAMES with the reason):\n" + "\n".join(f"{n}: {fs}" for n, fs in sorted(shared.items())))
