"""Every third-party module that ``src/`` or ``tests/`` imports is declared in
``pyproject.toml`` (read with :mod:`ast` and :mod:`tomllib`, nothing imported), and the
lock pins every declared distribution.

A module is third-party when it is neither in the standard library nor crplan's or the
tests' own; ``pytest.importorskip("name")`` counts as an import (a test that needs a
module must not skip silently because it was never installed). A module's distribution
is read from the installed metadata (``serial`` is pyserial's); where the module is not
installed, its own name is taken for the distribution's.
"""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from collections.abc import Iterator
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Top-level names that are the project's own: the package, the tests' package and the
#: modules the tests import from their own folders.
OWN = {"crplan", "tests"}


def _normal(name: str) -> str:
    """A distribution's name as PEP 503 compares them."""
    return re.sub(r"[-_.]+", "-", name).lower()


def declared(pyproject: Path) -> dict[str, set[str]]:
    """Each group of ``pyproject``'s requirements ("" for ``dependencies``, else the
    extra's name) -> the normalised distribution names it declares."""
    project = tomllib.loads(pyproject.read_text())["project"]
    groups = {"": project.get("dependencies", []),
              **project.get("optional-dependencies", {})}
    return {group: {_normal(re.split(r"[\s\[<>=!~;]", req, maxsplit=1)[0]) for req in reqs}
            for group, reqs in groups.items()}


def imported_modules(path: Path) -> Iterator[tuple[str, int]]:
    """``(top-level module, line)`` of every absolute import in ``path`` (function-level
    and ``TYPE_CHECKING`` ones too) and every ``pytest.importorskip("...")``, by line."""
    nodes = sorted((n for n in ast.walk(ast.parse(path.read_text(), str(path)))
                    if isinstance(n, (ast.Import, ast.ImportFrom, ast.Call))),
                   key=lambda n: (n.lineno, n.col_offset))
    for node in nodes:
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name.split(".")[0], node.lineno
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split(".")[0], node.lineno
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr == "importorskip" and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            yield node.args[0].value.split(".")[0], node.lineno


def local_modules(folder: Path) -> set[str]:
    """Names importable from the folders of ``folder``'s files (pytest's rootdir-relative
    imports: a test module importing a helper beside it)."""
    return {p.stem for p in folder.rglob("*.py")} | {p.name for p in folder.rglob("*")
                                                     if p.is_dir()}


def undeclared(folders: list[Path], names: set[str], own: set[str]) -> list[str]:
    """``path:line: module (distribution)`` for every third-party import in ``folders``
    whose distribution is not in ``names``."""
    distributions = metadata.packages_distributions()
    out = []
    for folder in folders:
        for path in sorted(folder.rglob("*.py")):
            for module, line in imported_modules(path):
                if module in sys.stdlib_module_names or module in own or module == "__future__":
                    continue
                dists = {_normal(d) for d in distributions.get(module, [module])}
                if not dists & names:
                    out.append(f"{path.relative_to(folder.parent)}:{line}: {module} "
                               f"(distribution {', '.join(sorted(dists))})")
    return out


def test_every_third_party_import_is_declared():
    groups = declared(ROOT / "pyproject.toml")
    names = set().union(*groups.values())
    own = OWN | local_modules(ROOT / "tests")
    offenders = undeclared([ROOT / "src", ROOT / "tests"], names, own)
    assert not offenders, (f"{len(offenders)} imports of undeclared distributions (add each "
                           f"to pyproject.toml's dependencies or an extra):\n"
                           + "\n".join(offenders))


def test_the_package_imports_only_what_it_depends_on():
    """``src/`` may import only ``dependencies`` and the ``bench`` extra (its optional
    OMPL comparison): never a test-only or dev-only distribution."""
    groups = declared(ROOT / "pyproject.toml")
    offenders = undeclared([ROOT / "src"], groups[""] | groups.get("bench", set()), OWN)
    assert not offenders, "\n".join(offenders)


def test_an_undeclared_import_is_found(tmp_path):
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "m.py").write_text(
        "import os\nimport numpy.linalg\nfrom serial import Serial\nimport pkg\n"
        "def f():\n    import llvmlite.ir\n"
        "import pytest\npsutil = pytest.importorskip('psutil')\nfrom . import m\n")
    found = undeclared([tmp_path / "pkg"], {"numpy", "pyserial"}, {"pkg"})
    assert [line.split(": ", 1)[1] for line in found] == [
        "llvmlite (distribution llvmlite)", "pytest (distribution pytest)",
        "psutil (distribution psutil)"]


def test_the_lock_pins_every_declared_distribution():
    lock = (ROOT / "requirements.lock").read_text().splitlines()
    pins = dict(line.split("==", 1) for line in lock if line and not line.startswith("#"))
    pinned = {_normal(name) for name in pins}
    groups = declared(ROOT / "pyproject.toml")
    wanted = groups[""] | groups["test"] | groups["dev"]
    assert wanted <= pinned, f"not in requirements.lock (run make lock): {wanted - pinned}"
    assert all(re.fullmatch(r"[0-9][0-9A-Za-z.+!-]*", v) for v in pins.values())
