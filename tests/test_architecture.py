"""The package's shape (STYLE.md): layers, import cycles, function sizes.

Read from the source with :mod:`ast`, not by importing it. Each check returns its
offenders as lines ``path:line: what``; a test fails listing all of them. The checks run
on ``src/crplan`` and, in the ``planted`` tests, on a small package written to a
temporary folder with one offender of each kind, so that each check is seen to fail.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from crplan import LAYERS

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "crplan"
#: Directly under the package and in no layer: the root module, its __main__, its data.
OUTSIDE = ("__init__", "__main__", "data")
MAX_PARAMETERS = 12
MAX_LINES = 80
#: The phrase that lets a function be longer, and a reason of some words after it.
WHY_THIS_LONG = re.compile(r"Why this long:\s*\S.{9,}", re.DOTALL)
_FUNCTIONS = (ast.FunctionDef, ast.AsyncFunctionDef)


# ------------------------------------------------------------------ reading the source
@dataclass(frozen=True)
class Import:
    """One module imported by one import statement."""

    line: int
    target: str  # dotted name of the module imported
    in_function: bool  # inside a function: runs when called, not at import time
    type_checking: bool  # inside ``if TYPE_CHECKING:``: never runs


def package_modules(package: Path) -> dict[str, Path]:
    """Dotted name of every module under ``package`` -> its file."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = [package.name, *path.relative_to(package).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _import_nodes(
    nodes: Iterable[ast.AST], in_function: bool = False, type_checking: bool = False
) -> Iterator[tuple[ast.Import | ast.ImportFrom, bool, bool]]:
    for node in nodes:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node, in_function, type_checking
        elif isinstance(node, ast.If) and _is_type_checking(node.test):
            yield from _import_nodes(node.body, in_function, True)
            yield from _import_nodes(node.orelse, in_function, type_checking)
        else:
            inner = in_function or isinstance(node, (*_FUNCTIONS, ast.Lambda))
            yield from _import_nodes(ast.iter_child_nodes(node), inner, type_checking)


def imports_of(module: str, path: Path, modules: Sequence[str]) -> list[Import]:
    """The package's own modules that ``module`` imports, statement by statement.

    ``from A import b`` imports ``A.b`` where that is a module, else ``A``; relative
    imports are resolved against the module's package.
    """
    root = module.split(".")[0]
    is_package = path.name == "__init__.py"
    out = []
    for node, in_function, type_checking in _import_nodes(ast.parse(path.read_text()).body):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        else:
            base = node.module or ""
            if node.level:
                parts = module.split(".") if is_package else module.split(".")[:-1]
                parts = parts[:len(parts) - node.level + 1]
                base = ".".join([*parts, *([node.module] if node.module else [])])
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                       for a in node.names]
        for target in dict.fromkeys(targets):
            if target == root or target.startswith(root + "."):
                out.append(Import(node.lineno, target, in_function, type_checking))
    return out


def _where(path: Path, line: int | None = None) -> str:
    """``src/crplan/...[:line]``: the path from the last folder named ``src``."""
    parts = path.parts
    shown = "/".join(parts[len(parts) - 1 - parts[::-1].index("src"):])
    return shown if line is None else f"{shown}:{line}"


# ------------------------------------------------------------------ layers
def layer_of(module: str) -> str:
    """The name directly under the package: ``crplan.geometry.section`` -> ``geometry``;
    the package itself -> ``__init__``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def upward_imports(package: Path, layers: Sequence[str]) -> list[str]:
    """Every import from a lower layer to a higher one, and every module in no layer.

    All imports count: at module level, inside functions (they run later, but the
    dependency is the same), and inside ``if TYPE_CHECKING:`` (a type annotation that
    names a higher layer's class is a dependency on it too; none exists today).
    """
    rank = {name: k for k, name in enumerate(layers)}
    modules = package_modules(package)
    out = []
    for module, path in modules.items():
        layer = layer_of(module)
        if layer in OUTSIDE:
            continue
        if layer not in rank:
            out.append(f"{_where(path)}: {module} is in no layer: add {layer!r} to "
                       f"crplan.LAYERS, in its place")
            continue
        for imp in imports_of(module, path, list(modules)):
            other = layer_of(imp.target)
            if other in rank and rank[other] > rank[layer]:
                kind = (" (in a function)" if imp.in_function else "") + (
                    " (under TYPE_CHECKING)" if imp.type_checking else "")
                out.append(f"{_where(path, imp.line)}: {module} ({layer}) imports "
                           f"{imp.target} ({other}){kind}")
    return out


# ------------------------------------------------------------------ cycles
def import_time_graph(package: Path) -> dict[str, dict[str, tuple[Path, int]]]:
    """Module -> the modules its import runs, each with where that import is written.

    Only imports that run at import time: at module level (including class bodies and
    ordinary ``if``/``try`` blocks), not inside functions or ``if TYPE_CHECKING:``.
    Importing ``a.b.c`` also runs the packages ``a.b`` on the way, unless they hold the
    importing module (they are then already being imported).
    """
    modules = package_modules(package)
    graph: dict[str, dict[str, tuple[Path, int]]] = {m: {} for m in modules}
    for module, path in modules.items():
        for imp in imports_of(module, path, list(modules)):
            if imp.in_function or imp.type_checking:
                continue
            parts = imp.target.split(".")
            packages = [".".join(parts[:k]) for k in range(1, len(parts))]
            ran = [p for p in packages if not (module + ".").startswith(p + ".")]
            for target in [*ran, imp.target]:
                if target in modules and target not in graph[module]:
                    graph[module][target] = (path, imp.line)
    return graph


def _strongly_connected(graph: dict[str, dict[str, object]]) -> list[list[str]]:
    """Tarjan's algorithm: the graph's strongly connected components."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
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
            out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def import_cycles(package: Path) -> list[str]:
    """One shortest cycle through each group of modules that import each other at
    import time, with where each of its imports is written."""
    graph = import_time_graph(package)
    out = []
    for component in _strongly_connected(graph):
        first = component[0]
        if len(component) == 1 and first not in graph[first]:
            continue
        inside = set(component)
        came_from: dict[str, str] = {}
        frontier = [first]
        while first not in came_from:  # breadth first, back to the first module
            nxt = []
            for v in frontier:
                for w in sorted(graph[v]):
                    if w in inside and w not in came_from:
                        came_from[w] = v
                        nxt.append(w)
            frontier = nxt
        cycle = [first]
        while len(cycle) == 1 or cycle[-1] != first:
            cycle.append(came_from[cycle[-1]])
        cycle.reverse()
        steps = "; ".join(f"{_where(*graph[a][b])} imports {b}"
                          for a, b in zip(cycle, cycle[1:]))
        out.append(f"{' -> '.join(cycle)} ({steps})")
    return out


# ------------------------------------------------------------------ function sizes
def oversized_functions(package: Path) -> list[str]:
    """Functions and methods with more than MAX_PARAMETERS parameters (``self`` and
    ``cls`` of a method not counted; ``*args`` and ``**kwargs`` count one each), or
    longer than MAX_LINES lines from ``def`` to their last line, docstring not counted,
    unless the docstring says "Why this long:" and a reason."""
    out = []
    for path in package_modules(package).values():
        tree = ast.parse(path.read_text())
        todo: list[tuple[ast.AST, str, bool]] = [(tree, "", False)]
        while todo:
            node, prefix, in_class = todo.pop()
            for child in ast.iter_child_nodes(node):
                if isinstance(child, ast.ClassDef):
                    todo.append((child, f"{prefix}{child.name}.", True))
                elif isinstance(child, _FUNCTIONS):
                    name = prefix + child.name
                    out += _function_offences(path, child, name, in_class)
                    todo.append((child, f"{name}.", False))
                else:
                    todo.append((child, prefix, in_class))
    return sorted(out, key=_offence_order)


def _function_offences(path: Path, node: ast.FunctionDef | ast.AsyncFunctionDef,
                       name: str, in_class: bool) -> list[str]:
    a = node.args
    positional = [*a.posonlyargs, *a.args]
    if in_class and positional and positional[0].arg in ("self", "cls"):
        positional = positional[1:]
    n_parameters = (len(positional) + len(a.kwonlyargs) + (a.vararg is not None)
                    + (a.kwarg is not None))
    lines = (node.end_lineno or node.lineno) - node.lineno + 1
    docstring = ast.get_docstring(node, clean=False) or ""
    first = node.body[0]
    if docstring and isinstance(first, ast.Expr):
        lines -= (first.end_lineno or first.lineno) - first.lineno + 1
    out = []
    where = _where(path, node.lineno)
    if n_parameters > MAX_PARAMETERS:
        out.append(f"{where}: {name} has {n_parameters} parameters (at most "
                   f"{MAX_PARAMETERS})")
    if lines > MAX_LINES and not WHY_THIS_LONG.search(docstring):
        out.append(f"{where}: {name} is {lines} lines long (at most {MAX_LINES} without "
                   f"'Why this long:' and a reason in its docstring)")
    return out


def _offence_order(line: str) -> tuple[str, int, str]:
    where, _, rest = line.partition(": ")
    file, _, number = where.rpartition(":")
    return file, int(number), rest


# ------------------------------------------------------------------ the tests
def _report(title: str, offenders: list[str]) -> str:
    return f"{len(offenders)} {title}:\n" + "\n".join(offenders)


def test_layers_are_named_once():
    assert isinstance(LAYERS, tuple) and len(set(LAYERS)) == len(LAYERS)
    assert not set(LAYERS) & set(OUTSIDE)
    assert LAYERS[0] == "errors" and LAYERS[-1] == "cli"


def test_no_import_from_a_lower_layer_to_a_higher_one():
    offenders = upward_imports(PACKAGE, LAYERS)
    assert not offenders, _report("imports from a lower layer to a higher one "
                                  f"(layers, lowest first: {', '.join(LAYERS)})", offenders)


def test_no_import_cycles_at_import_time():
    cycles = import_cycles(PACKAGE)
    assert not cycles, _report("import cycles at import time", cycles)


def test_functions_are_small():
    offenders = oversized_functions(PACKAGE)
    assert not offenders, _report("functions too large", offenders)


# ------------------------------------------------------------------ the checks fail
def _plant(tmp_path: Path, files: dict[str, str]) -> Path:
    package = tmp_path / "src" / "crplan"
    for name, text in {"__init__.py": "", **files}.items():
        (package / name).parent.mkdir(parents=True, exist_ok=True)
        (package / name).write_text(text)
    return package


def _long_function(name: str, lines: int, docstring: str = "") -> str:
    """A function ``lines`` long from ``def`` to ``return``, docstring not counted."""
    doc = f'    """{docstring}"""\n' if docstring else ""
    return f"def {name}():\n{doc}" + "    x = 0\n" * (lines - 2) + "    return x\n"


def test_planted_upward_imports_are_found(tmp_path):
    package = _plant(tmp_path, {
        "errors.py": "",
        "geometry/__init__.py": "",
        "geometry/env.py": (
            "from typing import TYPE_CHECKING\n"
            "import crplan.errors\n"
            "from crplan.geometry import env\n"  # same layer: fine
            "if TYPE_CHECKING:\n"
            "    from crplan.wear import store\n"
            "def f():\n"
            "    from ..planners.kernels import astar\n"
            "    return astar\n"),
        "planners/__init__.py": "from . import kernels\n",
        "planners/kernels.py": "from crplan import robot, errors, data\n",
        "wear/__init__.py": "",
        "wear/store.py": "",
        "robot.py": "",
        "data/__init__.py": "import crplan.cli\n",  # outside the order: not checked
        "stray.py": "import crplan.errors\n",
    })
    assert upward_imports(package, LAYERS) == [
        "src/crplan/geometry/env.py:5: crplan.geometry.env (geometry) imports "
        "crplan.wear.store (wear) (under TYPE_CHECKING)",
        "src/crplan/geometry/env.py:7: crplan.geometry.env (geometry) imports "
        "crplan.planners.kernels (planners) (in a function)",
        "src/crplan/planners/kernels.py:1: crplan.planners.kernels (planners) imports "
        "crplan.robot (robot)",
        "src/crplan/stray.py: crplan.stray is in no layer: add 'stray' to crplan.LAYERS, "
        "in its place",
    ]
    # a new layer between wear and robot is one entry in the tuple
    hardware = (*LAYERS[:LAYERS.index("robot")], "hardware", *LAYERS[LAYERS.index("robot"):])
    (package / "hardware.py").write_text("import crplan.robot\n")
    assert upward_imports(package, hardware)[2:] == [
        "src/crplan/hardware.py:1: crplan.hardware (hardware) imports crplan.robot (robot)",
        "src/crplan/planners/kernels.py:1: crplan.planners.kernels (planners) imports "
        "crplan.robot (robot)",
        "src/crplan/stray.py: crplan.stray is in no layer: add 'stray' to crplan.LAYERS, "
        "in its place",
    ]


def test_planted_import_cycles_are_found(tmp_path):
    package = _plant(tmp_path, {
        "errors.py": "def f():\n    import crplan.geometry.env\n",  # runs later: no cycle
        "geometry/__init__.py": "",
        # importing planners.b runs the package planners first, which imports a
        "geometry/env.py": "import crplan.errors\nfrom crplan.planners.b import y\n",
        "planners/__init__.py": "from .a import x\n",
        "planners/a.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                         "    import crplan.planners.c\nx = 1\n"
                         "class K:\n    from crplan.geometry import env\n",
        "planners/b.py": "y = 1\n",
        "planners/c.py": "import crplan.planners.a\n",  # only under TYPE_CHECKING back
        "wear/__init__.py": "import crplan.wear\n",  # a package importing itself
        "wear/store.py": "from crplan.wear import store\n",  # a module importing itself
    })
    assert import_cycles(package) == [
        "crplan.geometry.env -> crplan.planners -> crplan.planners.a -> crplan.geometry.env "
        "(src/crplan/geometry/env.py:2 imports crplan.planners; "
        "src/crplan/planners/__init__.py:1 imports crplan.planners.a; "
        "src/crplan/planners/a.py:6 imports crplan.geometry.env)",
        "crplan.wear -> crplan.wear (src/crplan/wear/__init__.py:1 imports crplan.wear)",
        "crplan.wear.store -> crplan.wear.store (src/crplan/wear/store.py:1 imports "
        "crplan.wear.store)",
    ]


def test_planted_large_functions_are_found(tmp_path):
    twelve = ", ".join(f"p{k}" for k in range(12))
    package = _plant(tmp_path, {
        "errors.py": (
            f"def ok({twelve}):\n    pass\n"
            f"def many({twelve}, *, extra):\n    pass\n"
            f"def star({twelve}, *args):\n    pass\n"
            f"class C:\n    def method(self, {twelve}):\n        pass\n"
            f"    @classmethod\n    def build(cls, {twelve}, more):\n        pass\n"),
        "geometry/__init__.py": (
            _long_function("eighty", 80)
            + _long_function("eighty_one", 81)
            + _long_function("documented", 80, "A docstring\n    on lines\n    not counted.")
            + _long_function("excused", 120, "Why this long: one heap, written out.")
            + _long_function("unexcused", 90, "Why this long:")
            + "def outer():\n" + "".join("    " + line + "\n" for line in
                                         _long_function("inner", 81).splitlines())),
    })
    assert oversized_functions(package) == [
        "src/crplan/errors.py:3: many has 13 parameters (at most 12)",
        "src/crplan/errors.py:5: star has 13 parameters (at most 12)",
        "src/crplan/errors.py:11: C.build has 13 parameters (at most 12)",
        "src/crplan/geometry/__init__.py:81: eighty_one is 81 lines long (at most 80 "
        "without 'Why this long:' and a reason in its docstring)",
        "src/crplan/geometry/__init__.py:366: unexcused is 90 lines long (at most 80 "
        "without 'Why this long:' and a reason in its docstring)",
        "src/crplan/geometry/__init__.py:457: outer is 82 lines long (at most 80 "
        "without 'Why this long:' and a reason in its docstring)",
        "src/crplan/geometry/__init__.py:458: outer.inner is 81 lines long (at most 80 "
        "without 'Why this long:' and a reason in its docstring)",
    ]
