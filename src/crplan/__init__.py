"""crplan: wear-aware motion planning for tendon-driven multi-section continuum robots.

Layers, lowest first (:data:`LAYERS`): a module imports from its own layer and lower
ones, never from a higher one (``tests/test_architecture.py`` checks every import).

- :mod:`crplan.errors`      -- the one exception tree
- :mod:`crplan.provenance`  -- what a result was computed with: source, commit, versions
- :mod:`crplan.ties`        -- ties between computed numbers decided by rule, not rounding
- :mod:`crplan.geometry`    -- section model, local environments, global environments
- :mod:`crplan.mechanics`   -- the geometry's physics: robot descriptions, Cosserat-rod and
  constant-curvature models, displacement control
- :mod:`crplan.decision`    -- AHP weights, criteria, the multi-fitness function
- :mod:`crplan.planners`    -- GA-AHP, A*-AHP, optimal, Pareto and beyond-the-paper planners
- :mod:`crplan.wear`        -- the SQLite wear store
- :mod:`crplan.hardware`    -- the board protocol, simulated boards, driver, execution
- :mod:`crplan.robot`       -- a robot that plans, executes and records
- :mod:`crplan.app`         -- the application layer: requests normalised once, for the
  CLI and the web server alike
- :mod:`crplan.api`         -- the Python API: plan, evaluate, execute, read wear in a few
  lines
- :mod:`crplan.plots`       -- figures
- :mod:`crplan.experiments` -- the paper's experiments and lifetime simulation
- :mod:`crplan.web`         -- the browser viewer and the HTTP server
- :mod:`crplan.cli`         -- the ``crplan`` command

``crplan`` itself (this file), ``crplan.__main__`` and the package data
(:mod:`crplan.data`) stand outside the order.

Importing ``crplan`` points numba's cache at a folder named by a digest of the package's
source (:func:`source_digest`, :func:`numba_cache_dir`), before numba is imported: the
compiled kernels inline functions of other modules (the whole-body search those of
``geometry/body.py`` and ``geometry/scene.py``), and numba's own cache checks only the
file of the function it compiled, so an edit of a callee would otherwise leave its
callers' stale machine code in use.
"""

from __future__ import annotations

import os
import sys

TYPE_CHECKING = False  # typing is not imported for this (nor collections.abc)
if TYPE_CHECKING:
    from collections.abc import Mapping

__version__ = "0.2.0"

#: The layers, lowest first; each is a module or package directly under ``crplan``.
#: A new layer is one entry here, in its place (and its line in the list above).
LAYERS: tuple[str, ...] = (
    "errors",
    "provenance",
    "ties",
    "geometry",
    "mechanics",
    "decision",
    "planners",
    "wear",
    "hardware",
    "robot",
    "app",
    "api",
    "plots",
    "experiments",
    "web",
    "cli",
)


#: What names the numba cache's folder: the package's own source files.
_SOURCE_SUFFIX = ".py"
_source_digest: str | None = None


def _source_files(folder: str) -> list[str]:
    """Every ``*.py`` under ``folder``, sorted, ``__pycache__`` left out (os.scandir:
    pathlib is not imported by ``import crplan``)."""
    out = []
    for entry in os.scandir(folder):
        if entry.is_dir(follow_symlinks=False):
            if entry.name != "__pycache__":
                out += _source_files(entry.path)
        elif entry.name.endswith(_SOURCE_SUFFIX):
            out.append(entry.path)
    return sorted(out)


def _read(path: str) -> bytes:
    """The bytes of the file at ``path`` (os.read: a third of ``open().read()``'s time)."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_BINARY", 0))
    try:
        chunks = []
        while chunk := os.read(fd, 1 << 20):
            chunks.append(chunk)
    finally:
        os.close(fd)
    return b"".join(chunks)


def source_digest() -> str:
    """A digest of the package's source: every ``crplan/**/*.py``, names and contents.

    Computed once per process (about a hundred small files: a few milliseconds). It names
    numba's cache folder (:func:`numba_cache_dir`) and is recorded with every result
    (:func:`crplan.provenance.provenance`).
    """
    global _source_digest
    if _source_digest is None:
        try:  # the built-in module: hashlib would first load OpenSSL (about 10 ms)
            from _blake2 import blake2b
        except ImportError:  # pragma: no cover - an interpreter without it
            from hashlib import blake2b
        root = os.path.dirname(os.path.abspath(__file__))
        h = blake2b(digest_size=10)
        for path in _source_files(root):
            data = _read(path)
            h.update(path[len(root) + 1:].replace(os.sep, "/").encode())
            h.update(len(data).to_bytes(8, "little"))
            h.update(data)
        _source_digest = h.hexdigest()
    return _source_digest


#: Set beside ``NUMBA_CACHE_DIR`` by :func:`_use_numba_cache_dir`: the folder it set and
#: the user's own ``NUMBA_CACHE_DIR`` ("" if none), so that a child process (which
#: inherits both), possibly of another source, derives its folder from the user's base,
#: not from its parent's folder.
_SET, _BASE = "CRPLAN_NUMBA_CACHE_SET", "CRPLAN_NUMBA_CACHE_BASE"


def numba_cache_dir(environ: Mapping[str, str] | None = None) -> str:
    """Where numba caches crplan's compiled kernels: ``$NUMBA_CACHE_DIR/<digest>`` if the
    user set ``NUMBA_CACHE_DIR``, else ``<cache>/numba/<digest>`` (``<cache>``:
    ``$CRPLAN_CACHE_DIR``, else ``~/.cache/crplan``, as for environments); ``<digest>``
    is :func:`source_digest`, so any edit of the source compiles afresh.

    ``environ`` defaults to ``os.environ``. A ``NUMBA_CACHE_DIR`` that crplan set itself
    (in a parent process) counts as the user's ``NUMBA_CACHE_DIR`` it was derived from.

    Examples
    --------
    >>> d = source_digest()
    >>> numba_cache_dir({"CRPLAN_CACHE_DIR": "/c"}) == f"/c/numba/{d}"
    True
    >>> numba_cache_dir({"NUMBA_CACHE_DIR": "/n", "CRPLAN_CACHE_DIR": "/c"}) == f"/n/{d}"
    True
    """
    env = os.environ if environ is None else environ
    user = env.get("NUMBA_CACHE_DIR") or None
    if user is not None and user == env.get(_SET):
        user = env.get(_BASE) or None
    digest = source_digest()
    if user is not None:
        return os.path.join(user, digest)
    return os.path.join(cache_root(env), "numba", digest)


def cache_root(environ: Mapping[str, str] | None = None) -> str:
    """crplan's cache folder: ``$CRPLAN_CACHE_DIR``, else ``~/.cache/crplan`` (built
    environments: :mod:`crplan.geometry.cache`; numba's: :func:`numba_cache_dir`)."""
    env = os.environ if environ is None else environ
    return env.get("CRPLAN_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache",
                                                         "crplan")


def _use_numba_cache_dir() -> None:
    """Set ``NUMBA_CACHE_DIR`` (for this process, and the children that inherit it); if
    numba was imported first, set its configuration too (it reads the variable once)."""
    user = os.environ.get("NUMBA_CACHE_DIR") or ""
    if user and user == os.environ.get(_SET):
        user = os.environ.get(_BASE, "")
    folder = numba_cache_dir()
    os.environ.update({"NUMBA_CACHE_DIR": folder, _SET: folder, _BASE: user})
    config = sys.modules.get("numba.core.config")
    if config is not None:
        config.CACHE_DIR = folder  # type: ignore[attr-defined]


_use_numba_cache_dir()
