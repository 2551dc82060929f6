"""numba's cache is keyed on the package's source (:func:`crplan.numba_cache_dir`): an edit
of a callee module compiles its callers afresh.

numba's own cache checks only the file of the function it compiled; a kernel of
``geometry/body.py`` that calls one of ``geometry/scene.py`` keeps the callee's machine
code in its cache entry. The tests here edit a copy of the package, never the checkout.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import crplan
from crplan import numba_cache_dir, source_digest

PACKAGE = Path(crplan.__file__).resolve().parent

#: Run in a fresh process on the copy: ``geometry.body.chain_clearance`` (compiled,
#: cached) calls ``geometry.scene.point_distance``, another module's kernel, for one
#: section of two samples beside a sphere; prints the clearance and where crplan and
#: numba's cache are.
KERNEL_CHAIN = """
import json, os
import numpy as np
import crplan
from crplan.geometry.body import chain_clearance
samples = np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, 10.0]]])
tips, rotations = np.array([[0.0, 0.0, 10.0]]), np.eye(3)[None]
scene = (np.array([[0.0, 0.0, 30.0, 5.0]]), np.zeros((0, 6)), np.zeros((0, 8)), 1.0)
value = chain_clearance(np.array([0]), (samples, tips, rotations), scene)
print(json.dumps({"value": float(value), "package": os.path.dirname(crplan.__file__),
                  "numba_cache_dir": os.environ["NUMBA_CACHE_DIR"]}))
"""

#: The edit of the callee: every obstacle 200 mm farther than it is.
CALLEE_EDIT = ("    return best\n\n\n#: Compiled: the distance of one point",
               "    return best + 200.0\n\n\n#: Compiled: the distance of one point")


def _copy_package(tmp_path: Path) -> Path:
    src = tmp_path / "src"
    shutil.copytree(PACKAGE, src / "crplan", ignore=shutil.ignore_patterns("__pycache__"))
    return src


def _run_chain(src: Path, cache: Path) -> dict[str, object]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "CRPLAN_NUMBA_CACHE_SET", "CRPLAN_NUMBA_CACHE_BASE",
                        "PYTHONPATH")}
    env.update(PYTHONPATH=str(src), CRPLAN_CACHE_DIR=str(cache), PYTHONDONTWRITEBYTECODE="1")
    done = subprocess.run([sys.executable, "-c", KERNEL_CHAIN], capture_output=True, text=True,
                          env=env, cwd=src.parent, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def _numba_files(folder: Path) -> set[Path]:
    return {p for pattern in ("*.nbi", "*.nbc") for p in folder.rglob(pattern)}


def test_an_edit_of_a_callee_module_is_compiled_afresh(tmp_path):
    checkout_before = _numba_files(PACKAGE)
    src, cache = _copy_package(tmp_path), tmp_path / "cache"
    first = _run_chain(src, cache)
    # the sphere's surface is 15 mm above the upper sample, the body's radius 1 mm
    assert first["value"] == 14.0
    assert Path(str(first["package"])) == src / "crplan"  # the copy ran, not the checkout
    first_dir = Path(str(first["numba_cache_dir"]))
    assert first_dir.parent == cache / "numba" and _numba_files(first_dir)  # cached there

    scene = src / "crplan" / "geometry" / "scene.py"
    text = scene.read_text()
    assert text.count(CALLEE_EDIT[0]) == 1
    scene.write_text(text.replace(*CALLEE_EDIT))
    second = _run_chain(src, cache)
    assert second["value"] == 214.0  # the edited callee, though body.py is unchanged
    assert Path(str(second["numba_cache_dir"])).parent == cache / "numba"
    assert second["numba_cache_dir"] != first["numba_cache_dir"]
    # numba wrote only into the cache folders: nothing beside the sources
    assert not _numba_files(src) and _numba_files(PACKAGE) == checkout_before


def test_the_cache_folder_is_named_by_the_source(tmp_path):
    digest = source_digest()
    assert len(digest) == 20 and int(digest, 16) >= 0
    home = str(Path("~/.cache/crplan/numba").expanduser() / digest)
    assert numba_cache_dir({}) == home
    assert numba_cache_dir({"CRPLAN_CACHE_DIR": str(tmp_path)}) == str(
        tmp_path / "numba" / digest)
    # a NUMBA_CACHE_DIR of the user's own gets the digest's subfolder
    assert numba_cache_dir({"NUMBA_CACHE_DIR": "/n", "CRPLAN_CACHE_DIR": "/c"}) == \
        os.path.join("/n", digest)
    # one that crplan set in a parent (of any source) counts as the base it came from
    parent = {"NUMBA_CACHE_DIR": "/n/other", "CRPLAN_NUMBA_CACHE_SET": "/n/other",
              "CRPLAN_NUMBA_CACHE_BASE": "/n"}
    assert numba_cache_dir(parent) == os.path.join("/n", digest)
    assert numba_cache_dir({**parent, "CRPLAN_NUMBA_CACHE_BASE": ""}) == home
    # this process: set on import, before numba was imported
    assert os.environ["NUMBA_CACHE_DIR"] == numba_cache_dir()
    from numba.core import config

    assert config.CACHE_DIR == os.environ["NUMBA_CACHE_DIR"]


def test_the_digest_follows_names_and_contents(tmp_path):
    src = _copy_package(tmp_path)
    code = "import crplan; print(crplan.source_digest())"

    def digest() -> str:
        env = {**os.environ, "PYTHONPATH": str(src), "PYTHONDONTWRITEBYTECODE": "1"}
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              env=env, check=True, timeout=60).stdout.strip()

    assert digest() == source_digest()  # the copy's source is the checkout's
    (src / "crplan" / "errors.py").rename(src / "crplan" / "errors_.py")
    renamed = digest()
    (src / "crplan" / "errors_.py").rename(src / "crplan" / "errors.py")
    with (src / "crplan" / "errors.py").open("a") as f:
        f.write("\n")
    assert len({source_digest(), renamed, digest()}) == 3
