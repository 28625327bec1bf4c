"""The layers of the package (docs/architecture.md): a lower layer never imports a higher
one, and no two modules import each other, directly or round a longer cycle; and no
object reaches into another module's private members (``obj._name``).

Every import counts, at the top of a module or inside a function: an import deferred
into a function still makes the two modules depend on each other.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "flowlight"

# layer -> the layers it may import (besides itself). A layer is a subpackage of
# flowlight or one of its top-level modules; "flowlight" is the package's own
# __init__, the public facade over all of them.
ALLOWED = {
    "version": set(),
    "arguments": set(),
    "model": set(),
    "resources": {"model"},
    "io": {"model"},
    "backends": {"model", "resources"},
    "solve": {"model", "backends"},
    "light": {"model", "solve"},
    "render": {"model", "io", "backends", "solve", "light", "resources", "arguments"},
    "study": {"model", "io", "backends", "solve", "light", "version", "arguments"},
    "apps": {"model", "io", "backends", "solve", "light", "render", "study", "resources", "version", "arguments"},
    "cli": {"model", "io", "backends", "solve", "light", "render", "study", "apps", "version", "arguments"},
    "__main__": {"cli"},
}
ALLOWED["flowlight"] = set(ALLOWED) - {"flowlight", "__main__", "cli"}


def module_files(root: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every module of the package at ``root``."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def imports_of(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The package's own modules that module ``name`` imports, anywhere in its body."""
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            # `from package import module` depends on that module; `from module import name` on the module
            targets = [f"{module}.{alias.name}" if f"{module}.{alias.name}" in modules else module for alias in node.names]
        else:
            continue
        for target in targets:
            # `import a.b.c` runs a, a.b and a.b.c: the deepest one that is ours counts
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


def layer_of(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def import_graph(root: Path) -> dict[str, set[str]]:
    modules = module_files(root)
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def layer_violations(graph: dict[str, set[str]], allowed: dict[str, set[str]]) -> list[str]:
    bad = []
    for module, targets in sorted(graph.items()):
        here = layer_of(module)
        if here not in allowed:
            bad.append(f"{module}: layer {here!r} is not in the layer table")
            continue
        for target in sorted(targets):
            there = layer_of(target)
            if there != here and there not in allowed[here]:
                bad.append(f"{module} imports {target}: layer {here!r} may not import {there!r}")
    return bad


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected set of more than one module (Tarjan), sorted."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


@pytest.fixture(scope="module")
def graph():
    return import_graph(PACKAGE)


def test_no_lower_layer_imports_a_higher_one(graph):
    bad = layer_violations(graph, ALLOWED)
    assert not bad, "\n".join(bad)


def test_no_import_cycles(graph):
    found = cycles(graph)
    assert not found, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in found)


def test_every_subpackage_says_what_it_owns_and_may_import():
    for init in sorted(PACKAGE.rglob("__init__.py")):
        doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8")))
        assert doc, f"{init.relative_to(PACKAGE.parent)} has no docstring"
        if init.parent != PACKAGE:
            assert "May import" in doc, f"{init.relative_to(PACKAGE.parent)}: the docstring does not say what it may import"


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def _own(node: ast.AST) -> bool:
    """``self``, ``cls`` or ``super()``: an object reaching its own members."""
    if isinstance(node, ast.Name):
        return node.id in ("self", "cls")
    return isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "super"


def private_names(tree: ast.AST) -> set[str]:
    """The single-underscore names a module defines: functions, classes, arguments,
    variables and attributes it assigns (``self._x = ...``)."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            names.add(node.attr)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        elif isinstance(node, ast.arg):
            names.add(node.arg)
    return {name for name in names if _private(name)}


def private_reaches(root: Path) -> list[str]:
    """Every ``obj._name`` in the package at ``root`` whose object is not ``self``,
    ``cls`` or ``super()`` and whose name another module of the package defines (and
    every ``from flowlight... import _name``): a class reaching into another's members
    instead of a declared interface."""
    trees = {path: ast.parse(path.read_text(encoding="utf-8"), filename=str(path)) for path in sorted(root.rglob("*.py"))}
    defined = {path: private_names(tree) for path, tree in trees.items()}
    bad = []
    for path, tree in trees.items():
        elsewhere = set().union(*(names for other, names in defined.items() if other != path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and _private(node.attr) and not _own(node.value) and node.attr in elsewhere:
                bad.append(f"{path.relative_to(root.parent)}:{node.lineno}: {ast.unparse(node.value)}.{node.attr}")
            elif isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith(root.name)):
                for alias in node.names:  # `from flowlight.x import _name`: the same reach, by import
                    if _private(alias.name) and alias.name in elsewhere:
                        bad.append(f"{path.relative_to(root.parent)}:{node.lineno}: import {alias.name}")
    return sorted(bad)


def test_no_object_reaches_into_another_modules_private_members():
    bad = private_reaches(PACKAGE)
    assert not bad, "private members reached across modules (declare a public interface):\n" + "\n".join(bad)


_NAME_TEST = re.compile(r"""\bmodel\s*[!=]=\s*["'](?:flow|lpv)["']|["'](?:flow|lpv)["']\s*[!=]=\s*\w*model\b""")


def model_name_tests(root: Path) -> list[str]:
    """Every ``model == "lpv"`` (or ``!=``, or ``"flow"``) outside the model registry
    (``backends/__init__.py``, ``backends/models.py``): a variant is an object to ask,
    not a string to test."""
    bad = []
    for path in sorted(root.rglob("*.py")):
        if path.relative_to(root).as_posix() in ("backends/models.py", "backends/__init__.py"):
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if _NAME_TEST.search(line):
                bad.append(f"{path.relative_to(root.parent)}:{number}: {line.strip()}")
    return bad


def test_no_model_is_tested_by_its_name_outside_the_registry():
    bad = model_name_tests(PACKAGE)
    assert not bad, "ask the model object (flowlight.backends.models), not its name:\n" + "\n".join(bad)


LONGEST = 550  # lines: the house's 500 (docs/architecture.md) with slack for docstrings


def test_no_module_past_the_size_a_reader_holds():
    lengths = {str(p.relative_to(PACKAGE.parent)): len(p.read_text(encoding="utf-8").splitlines()) for p in PACKAGE.rglob("*.py")}
    big = {name: n for name, n in lengths.items() if n > LONGEST}
    assert not big, f"modules over {LONGEST} lines: {big}"


def _write(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root / "flowlight"


def test_the_checker_sees_a_cycle_and_an_upward_import(tmp_path):
    # the checker itself, on a small package made to break both rules: it must not pass
    # whatever it is given
    pkg = _write(
        tmp_path,
        {
            "flowlight/__init__.py": '"""x"""\n',
            "flowlight/model/__init__.py": '"""x"""\n',
            "flowlight/model/scene.py": "def f():\n    from flowlight.light import direct\n",
            "flowlight/light/__init__.py": '"""x"""\n',
            "flowlight/light/direct.py": "from ..model.scene import f\n",
        },
    )
    graph = import_graph(pkg)
    assert graph["flowlight.model.scene"] == {"flowlight.light.direct"}
    assert graph["flowlight.light.direct"] == {"flowlight.model.scene"}
    assert cycles(graph) == [["flowlight.light.direct", "flowlight.model.scene"]]
    assert layer_violations(graph, ALLOWED) == ["flowlight.model.scene imports flowlight.light.direct: layer 'model' may not import 'light'"]


def test_the_checker_sees_a_private_member_reached_from_another_module(tmp_path):
    pkg = _write(
        tmp_path,
        {
            "flowlight/__init__.py": '"""x"""\n',
            "flowlight/a.py": "class A:\n    def __init__(self):\n        self._buffer = 1\n        self._own = 2\n\n    def f(self, other: 'A'):\n        return self._own + super().__init__()\n",
            "flowlight/b.py": "def g(a):\n    return a._buffer + a.public + a.__class__\n",
            "flowlight/c.py": "from flowlight.a import A, _own\nfrom os import _exit\n",
        },
    )
    assert private_reaches(pkg) == ["flowlight/b.py:2: a._buffer", "flowlight/c.py:1: import _own"]


def test_the_checker_sees_a_model_tested_by_its_name(tmp_path):
    pkg = _write(tmp_path, {"flowlight/x.py": 'def f(sim, model):\n    if model == "lpv":\n        return sim.model != \'flow\'\n'})
    assert model_name_tests(pkg) == ['flowlight/x.py:2: if model == "lpv":', "flowlight/x.py:3: return sim.model != 'flow'"]
