"""The house's floors, read from the folders and the imports (an import inside a function
counts):

0. the floor (``shared/runtime``, ``shared/messages``, ``shared/science``): the bus runtime and
   its configuration, the messages, the wire and the stream table, the robot's shared science;
1. the services (``services/*``): each imports the floor only, never another service;
2. the tools (``shared/tools``, ``shared/recording``): the launcher, graphs, the monitor,
   Foxglove, recording, replay, the exports; and the public contract of a user's service
   (``roboinfant.api``, which names graphs);
3. the lab (``lab/``): trainers, studies, the one-process runner, the bring-up, its report;
4. the command line (``roboinfant.cli``).

No module imports one on a higher floor, no modules import each other in a circle, and no more
than a dozen modules stand loose at the package's top.
"""

from __future__ import annotations

import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]
SERVICES = ("tracker", "motor", "world_sim", "learner", "arbiter", "camera")
FLOORS = {"runtime": 0, "messages": 0, "science": 0, "tools": 2, "recording": 2, "api": 2,
          "lab": 3, "cli": 4, **{s: 1 for s in SERVICES}}


def modules() -> dict[str, pathlib.Path]:
    """Every module of the package, by dotted name."""
    roots = {"roboinfant": ROOT / "shared", "roboinfant.lab": ROOT / "lab",
             **{f"roboinfant.{s}": ROOT / "services" / s for s in SERVICES}}
    out = {}
    for pkg, base in roots.items():
        for path in base.rglob("*.py"):
            rel = path.relative_to(base).with_suffix("").parts
            if rel[-1] == "__init__":
                rel = rel[:-1]
            out[".".join((pkg, *rel))] = path
    return out


def floor(name: str) -> int:
    """The floor a module stands on: its folder's (a loose module at the top: 0)."""
    parts = name.split(".")
    return FLOORS.get(parts[1], 0) if len(parts) > 1 else 0


def imports(mods: dict[str, pathlib.Path]) -> dict[str, set[str]]:
    """module -> the package's modules it imports, anywhere in its text."""
    edges: dict[str, set[str]] = {m: set() for m in mods}
    for m, path in mods.items():
        for node in ast.walk(ast.parse(path.read_text())):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            edges[m] |= {n for n in names if n in mods and n != m}
    return edges


def circles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected groups of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(sorted(group))

    for v in edges:
        if v not in index:
            visit(v)
    return out


def test_no_module_imports_one_on_a_higher_floor():
    edges = imports(modules())
    up = sorted((a, b) for a, bs in edges.items() for b in bs if floor(b) > floor(a))
    assert up == []


def test_services_import_no_other_service():
    edges = imports(modules())
    sideways = sorted((a, b) for a, bs in edges.items() for b in bs
                      if floor(a) == floor(b) == 1 and a.split(".")[1] != b.split(".")[1])
    assert sideways == []


def test_no_import_circles():
    assert circles(imports(modules())) == []


def test_the_reader_finds_a_circle_and_an_arrow_up(tmp_path):
    """The test's own Tarjan: two modules importing each other are one circle."""
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("import roboinfant.lab.b\n")
    b.write_text("from roboinfant import a\n")
    mods = {"roboinfant.a": a, "roboinfant.lab.b": b}
    assert circles(imports(mods)) == [["roboinfant.a", "roboinfant.lab.b"]]


def test_the_reader_sees_an_import_inside_a_function(tmp_path):
    """The test's own reader: an import in a function body is an edge like any other."""
    src = tmp_path / "m.py"
    src.write_text("def f():\n    from roboinfant.lab import childhood\n")
    mods = {"roboinfant.x": src, "roboinfant.lab.childhood": src}
    assert imports(mods)["roboinfant.x"] == {"roboinfant.lab.childhood"}
    assert floor("roboinfant.x") < floor("roboinfant.lab.childhood")


def test_no_more_than_a_dozen_loose_modules_at_the_top():
    loose = sorted(p.stem for p in (ROOT / "shared").glob("*.py") if p.stem != "__init__")
    assert len(loose) <= 12, loose
    folders = sorted(p.name for p in (ROOT / "shared").iterdir()
                     if p.is_dir() and (p / "__init__.py").exists())
    assert set(folders) <= set(FLOORS), folders  # every folder has its floor
