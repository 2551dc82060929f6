"""What a result was computed with: crplan's source and commit, Python and the libraries
whose releases change numbers or compiled code.

One function, :func:`provenance`, recorded in ``crplan reproduce``'s ``manifest.json``,
in the benchmarks' output and in every row of a study; a study's client refuses workers
whose provenance differs from its own (:func:`differences`). Versions are read from the
installed distributions' metadata, so nothing here imports numpy, numba or dask.
"""

from __future__ import annotations

import functools
import os
import platform
import subprocess
from importlib import metadata
from typing import Any

from crplan import __version__, source_digest

#: The libraries recorded, by distribution name: numerics, compiled code, the study's
#: cluster.
LIBRARIES = ("numpy", "scipy", "numba", "llvmlite", "dask")
#: The keys of :func:`provenance`, in order.
KEYS = ("crplan", "crplan_source", "git_commit", "git_dirty", "python", *LIBRARIES)


def library_version(name: str) -> str | None:
    """The installed version of distribution ``name``, or ``None`` if it is not installed.

    Examples
    --------
    >>> library_version("no-such-distribution") is None
    True
    """
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _git(folder: str, *args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", folder, *args], capture_output=True, text=True,
                              timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):  # no git, or it hangs
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def git_state(folder: str | None = None) -> tuple[str | None, bool | None]:
    """``(commit, dirty)`` of the git checkout that holds ``folder`` (default: this
    package's folder), ``dirty`` meaning its files under ``folder`` differ from the
    commit; ``(None, None)`` when the package is not in a checkout (an installed wheel)
    or git is missing.

    The package's own files must be tracked by that checkout: a copy installed into a
    virtual environment that lies inside some checkout is not that checkout's commit.
    """
    here = folder or os.path.dirname(os.path.abspath(__file__))
    if _git(here, "ls-files", "--error-unmatch", "--", "__init__.py") is None:
        return None, None
    commit = _git(here, "rev-parse", "HEAD")
    if commit is None:
        return None, None
    status = _git(here, "status", "--porcelain", "--untracked-files=no", "--", ".")
    return commit, (None if status is None else bool(status))


def provenance() -> dict[str, Any]:
    """What this process computes with, as a flat dict of :data:`KEYS`: crplan's version,
    the digest of its source (:func:`crplan.source_digest`: it names the numba cache
    too), the git commit and whether the package's files differ from it (both ``None``
    outside a git checkout), the Python version and each of :data:`LIBRARIES`' versions
    (``None`` if not installed).

    Read once per process (the git calls cost some milliseconds); each call returns a
    new dict.

    Examples
    --------
    >>> p = provenance()
    >>> list(p) == list(KEYS) and p["python"] == platform.python_version()
    True
    """
    return dict(_read_provenance())


@functools.cache
def _read_provenance() -> dict[str, Any]:
    commit, dirty = git_state()
    return {"crplan": __version__, "crplan_source": source_digest(), "git_commit": commit,
            "git_dirty": dirty, "python": platform.python_version(),
            **{name: library_version(name) for name in LIBRARIES}}


#: Compared between a study's client and its workers: all but ``git_dirty`` (an edited
#: file shows in the source digest) and ``git_commit``, compared only where both know it
#: (a worker installed from a wheel of the same source has none).
COMPARED = tuple(k for k in KEYS if k not in ("git_dirty", "git_commit"))


def differences(theirs: dict[str, Any], mine: dict[str, Any]) -> list[str]:
    """What differs between two provenances, one ``key theirs != mine`` each: the keys
    of :data:`COMPARED`, and ``git_commit`` where both have one.

    Examples
    --------
    >>> a = {"crplan": "0.2.0", "numpy": "2.4.6", "git_commit": None}
    >>> differences({**a, "numpy": "2.3.0"}, a)
    ['numpy 2.3.0 != 2.4.6']
    >>> differences({**a, "git_commit": "abc"}, a)  # one side does not know its commit
    []
    """
    keys = [k for k in COMPARED if k in theirs or k in mine]
    if theirs.get("git_commit") and mine.get("git_commit"):
        keys.append("git_commit")
    return [f"{k} {_short(k, theirs.get(k))} != {_short(k, mine.get(k))}"
            for k in keys if theirs.get(k) != mine.get(k)]


def _short(key: str, value: Any) -> str:
    if key == "git_commit" and isinstance(value, str):
        return value[:12]
    return "none" if value is None else str(value)
