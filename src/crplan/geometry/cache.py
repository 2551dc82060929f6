"""On-disk cache of built environments, keyed by their parameters.

Environment 1 at the hardware limit (m = 1) has about a million points; loading it from
the cache is faster than building it (both timed in ``crplan bench --suite hardware``).
The cache stores a workspace type's own arrays (:meth:`Environment.array_fields`) and what
searches derive from them (adjacency, landmark hops). A cache file is trusted
only if its parameters and its checksum match; anything else (a corrupted, truncated or
foreign file) is rebuilt and rewritten, atomically.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from crplan import cache_root
from crplan.geometry.environments import Environment, build_environment, workspace_type
from crplan.geometry.section import SectionParameters

#: Bump when the construction changes, so old cache files are not trusted.
FORMAT_VERSION = 5
#: Smaller environments build faster than a file loads: they are not cached.
MIN_CACHED_POINTS = 20_000
#: What the cache keeps beside a workspace's own arrays (:meth:`Environment.array_fields`).
_DERIVED = ("indptr", "neighbours", "edge_ids", "hop_landmarks")


def cache_dir() -> Path:
    """``$CRPLAN_CACHE_DIR``, else ``~/.cache/crplan`` (:func:`crplan.cache_root`)."""
    return Path(cache_root())


def _params(kind: int | str, section: SectionParameters) -> dict[str, object]:
    """What a cache file must have been built from: the kind, the workspace type (its
    module, name and ``format_version``, which its author bumps when ``build`` changes)
    and the section parameters."""
    cls = workspace_type(kind)
    return {"kind": kind, **section.as_dict(), "format": FORMAT_VERSION,
            "type": f"{cls.__module__}.{cls.__qualname__}",
            "type_format": cls.format_version}


def cache_path(kind: int | str, section: SectionParameters, folder: Path | None = None) -> Path:
    key = hashlib.sha256(json.dumps(_params(kind, section), sort_keys=True).encode())
    safe = "".join(ch if ch.isalnum() else "_" for ch in str(kind))[:32]
    return (folder or cache_dir()) / f"environment-{safe}-{key.hexdigest()[:16]}.npz"


def _digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.data)
    return h.hexdigest()


def _save(env: Environment, path: Path) -> None:
    indptr, nbr, eid = env.adjacency
    arrays = {name: getattr(env, name) for name in env.array_fields()}
    arrays.update(indptr=indptr, neighbours=nbr, edge_ids=eid, hop_landmarks=env.hop_landmarks)
    meta = json.dumps({"params": _params(env.kind, env.section), "digest": _digest(arrays)})
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, meta=np.array(meta), **arrays)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _load(kind: int | str, section: SectionParameters, path: Path) -> Environment | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            arrays = {name: z[name] for name in z.files if name != "meta"}
    except Exception:  # any unreadable file is rebuilt, never trusted
        return None
    if meta.get("params") != _params(kind, section) or meta.get("digest") != _digest(arrays):
        return None
    cls = workspace_type(kind)
    if set(arrays) != set(cls.array_fields()) | set(_DERIVED):
        return None
    if not _consistent(arrays):
        return None
    env = cls.from_arrays(section, arrays)
    env._csr = (arrays["indptr"], arrays["neighbours"], arrays["edge_ids"])
    env.__dict__["hop_landmarks"] = arrays["hop_landmarks"]
    return env


def _consistent(a: dict[str, np.ndarray]) -> bool:
    """Cheap checks that the arrays the compiled searches index without bounds checks
    fit together (a file can carry a matching digest and still be wrong)."""
    try:
        n, e = a["points"].shape[0], a["edges"].shape[0]
        indptr, nbr, eid = a["indptr"], a["neighbours"], a["edge_ids"]
        return bool(
            a["points"].shape == (n, 3) and a["edges"].shape == (e, 2)
            and indptr.shape == (n + 1,) and indptr[0] == 0 and np.all(np.diff(indptr) >= 0)
            and indptr[-1] == nbr.shape[0] == eid.shape[0] == 2 * e
            and (e == 0 or (0 <= a["edges"].min() and a["edges"].max() < n))
            and (nbr.size == 0 or (0 <= nbr.min() and nbr.max() < n
                                   and 0 <= eid.min() and eid.max() < e))
            and a["edge_motor"].shape == (e,) and a["edge_steps"].shape == (e,)
            and a["point_class"].shape == (n,) and a["hop_landmarks"].shape[-1] == n)
    except (KeyError, ValueError, IndexError, AttributeError):
        return False


def load_environment(
    kind: int | str, section: SectionParameters | None = None, *, folder: Path | None = None,
    use_cache: bool = True,
) -> Environment:
    """Environment ``kind`` from the cache when valid, else built (and cached if large).

    Examples
    --------
    >>> load_environment(2).n_points  # small: built, not cached
    61
    """
    section = section or SectionParameters()
    kind = workspace_type(kind).kind  # "1" and 1 are one kind, one file
    if not use_cache:
        return build_environment(kind, section)
    path = cache_path(kind, section, folder)
    if path.exists():
        env = _load(kind, section, path)
        if env is not None:
            return env
    env = build_environment(kind, section)
    if env.n_points >= MIN_CACHED_POINTS:
        try:
            _save(env, path)
        except OSError:  # a read-only home still plans, only slower to start
            pass
    return env
