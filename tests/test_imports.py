"""The import graph of the hrtgl package, read from the source (ast, nothing imported):
no cycles, and the library never imports the command line (hrtgl.commands and its entry
points hrtgl.cli, hrtgl.__main__)."""
from __future__ import annotations

import ast

from helpers import ROOT

PACKAGE = ROOT / "hrtgl"


def modules() -> dict[str, tuple]:
    """{dotted name: (path, is a package)} of every module under hrtgl/."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_package else parts)] = (path, is_package)
    return out


def imports(name: str, mods: dict) -> set[str]:
    """The hrtgl modules ``name`` imports anywhere in its file (inside functions too: a
    deferred import still closes a cycle). ``from P import x`` counts as P.x when that is a
    module, else as P."""
    path, is_package = mods[name]
    here = name.split(".") if is_package else name.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[:len(here) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            for a in node.names:
                sub = f"{module}.{a.name}"
                found.add(sub if sub in mods else module)
    return {m for m in found if m in mods and m != name}


def graph() -> dict[str, set[str]]:
    mods = modules()
    return {m: imports(m, mods) for m in mods}


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(g[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def is_cli(name: str) -> bool:
    """The command line: hrtgl.commands, and the entry points that start it."""
    return name in ("hrtgl.cli", "hrtgl.__main__", "hrtgl.commands") or name.startswith("hrtgl.commands.")


def test_the_graph_is_read():
    g = graph()
    assert "hrtgl.renderer" in g and "hrtgl.commands.render" in g
    assert "hrtgl.cameras" in g["hrtgl.renderer"]          # from .cameras import ...
    assert "hrtgl.gl" in g["hrtgl.player.loop"]            # from .. import gl: the module, not the package
    assert "hrtgl.renderer" in g["hrtgl.commands.compare"]  # from ..renderer import ...


def test_no_import_cycles():
    found = cycles(graph())
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_the_library_does_not_import_the_command_line():
    bad = sorted(f"{m} imports {dep}" for m, deps in graph().items() if not is_cli(m)
                 for dep in deps if is_cli(dep))
    assert not bad, "; ".join(bad)


def test_cycle_finder_finds_cycles():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
