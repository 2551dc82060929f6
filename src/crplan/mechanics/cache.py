"""On-disk cache of mechanics results (grid comparisons, the model-error table), like
the environments' (:mod:`crplan.geometry.cache`): a JSON file per result under
``<cache>/mechanics/``, keyed by everything it was computed from -- the robot
description, the models and their parameters, the loads, the grid -- and by crplan's
source digest (:func:`crplan.source_digest`), so that any edit of the code computes
afresh. A file is trusted only if the key it stores is the key asked for; an unreadable
or foreign file is recomputed and rewritten, atomically. Writing is best effort: a
cache folder that cannot be written only costs the time.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from crplan import cache_root, source_digest

#: Bump when a cached result's form changes.
FORMAT_VERSION = 1


def cache_file(name: str, key: dict[str, Any]) -> tuple[Path, str]:
    """The file for result ``name`` under ``key``, and the key's canonical text."""
    text = json.dumps({"name": name, "key": key, "source": source_digest(),
                       "format": FORMAT_VERSION}, sort_keys=True, default=str)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    return Path(cache_root()) / "mechanics" / f"{name}-{digest}.json", text


def cached_result(name: str, key: dict[str, Any], compute: Callable[[], dict[str, Any]],
                  use_cache: bool = True) -> dict[str, Any]:
    """``compute()``'s result, from the cache when a file of the same key is there (its
    ``from_cache`` then True; ``seconds`` in it are the original computation's)."""
    if not use_cache:
        return compute()
    path, text = cache_file(name, key)
    try:
        stored = json.loads(path.read_text())
        if isinstance(stored, dict) and stored.get("key") == text:
            return {**stored["result"], "from_cache": True}
    except (OSError, ValueError, KeyError, TypeError):
        pass
    result = compute()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            json.dump({"key": text, "result": result}, f)
        os.replace(tmp, path)
    except OSError:
        pass
    return {**result, "from_cache": False}
