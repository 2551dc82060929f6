from __future__ import annotations

import ctypes
import gc
import json
import os
import re
import tempfile
from pathlib import Path

import pytest
from hypothesis import settings

from crplan.geometry.environments import build_environment


def _one_blas_thread() -> None:
    """One OpenBLAS thread in the test processes: on a machine whose cores are busy,
    OpenBLAS's spinning threads made small SVDs (the paper profile's rank tests) five
    times slower than one thread; the suite multiplies no matrix large enough to gain
    from more. numpy's OpenBLAS is loaded before this file (a plugin imports numpy), so
    it is told through its own call; scipy's and the worker processes' read the
    variable when they load."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    if os.environ["OPENBLAS_NUM_THREADS"] != "1":
        return
    try:
        with open("/proc/self/maps") as maps:
            libraries = {line.split()[-1] for line in maps if "openblas" in line}
    except OSError:
        return
    for path in libraries:
        library = ctypes.CDLL(path)
        for name in ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
                     "openblas_set_num_threads64_", "openblas_set_num_threads"):
            if hasattr(library, name):
                getattr(library, name)(1)
                break


_one_blas_thread()

DATA = Path(__file__).parent / "data"

# Hypothesis keeps a cache of the constants in the code under test in its storage folder,
# ``.hypothesis/`` in the working folder: moved out of the checkout, kept between runs.
os.environ.setdefault("HYPOTHESIS_STORAGE_DIRECTORY",
                      str(Path(tempfile.gettempdir()) / "crplan-hypothesis"))
# Hypothesis profiles (issue 28). ``ci``, the default: the examples are drawn from a fixed
# seed (derandomize) and no example database is kept, so two runs try the very same
# examples; each test says how many in its own ``@settings``, and the total run is
# printed after the tests. ``explore`` draws fresh examples each run, for looking for new
# counterexamples by hand: ``HYPOTHESIS_PROFILE=explore pytest tests/planners``.
settings.register_profile("ci", derandomize=True, database=None, deadline=None,
                          print_blob=True)
settings.register_profile("explore", derandomize=False, database=None, deadline=None,
                          print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

#: Examples hypothesis ran (passing, failing, invalid) over the session, by test.
EXAMPLES: dict[str, int] = {}
_CASES = re.compile(r"(\d+) passing, (\d+) failing, and (\d+) invalid")


@pytest.fixture(scope="session")
def env1():
    return build_environment(1)


@pytest.fixture(scope="session")
def env2():
    return build_environment(2)


@pytest.fixture(scope="session")
def appendix_paths():
    return json.loads((DATA / "appendix_paths.json").read_text())


def validate_path(env, path, start, goal=None):
    """Every step joins neighbours, starts at start (and ends at goal if given)."""
    assert path[0] == start
    if goal is not None:
        assert path[-1] == goal
    assert env.first_invalid_step(path) is None


def pytest_runtest_teardown(item):
    stats = getattr(item, "hypothesis_statistics", None)  # set by hypothesis's plugin
    if stats:
        EXAMPLES[item.nodeid] = sum(int(n) for m in _CASES.finditer(stats) for n in m.groups())


def _open_files() -> list[str]:
    """Regular files this process holds open (Linux: /proc/self/fd), but its own
    standard streams and pytest's capture files (deleted temporary files)."""
    out = []
    try:
        fds = os.listdir("/proc/self/fd")
    except OSError:
        return out
    for fd in fds:
        try:
            target = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            continue
        if target.startswith("/") and not target.endswith(" (deleted)") \
                and not target.startswith(("/dev/", "/proc/")) and os.path.isfile(target):
            out.append(target)
    return out


_FILES_AT_START: set[str] = set()


def pytest_sessionstart(session):
    _FILES_AT_START.update(_open_files())


def pytest_sessionfinish(session, exitstatus):
    """No test leaves a file open (issue 28: unclosed stores). Python 3.11's sqlite3 gives
    no ResourceWarning for a connection never closed, so this asks the OS: whatever is
    still open once garbage is collected fails the run."""
    gc.collect()
    left = sorted(set(_open_files()) - _FILES_AT_START)
    # the files tests make (stores, state files, locks: under the temporary folder or the
    # checkout); a library's own (matplotlib's fonts under /usr/share) are not ours
    ours = (os.path.realpath(tempfile.gettempdir()) + os.sep,
            os.path.realpath(os.path.dirname(os.path.dirname(__file__))) + os.sep)
    left = [f for f in left if f.startswith(ours) and not f.endswith((".so", ".pyc"))
            and "/site-packages/" not in f and "/.venv/" not in f]
    session.config._crplan_files_left_open = left
    if left and session.exitstatus == 0:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter, config):
    if EXAMPLES:
        profile = settings.get_current_profile_name()
        terminalreporter.write_line(
            f"hypothesis (profile {profile}): {len(EXAMPLES)} tests, "
            f"{sum(EXAMPLES.values())} examples")
    left = getattr(config, "_crplan_files_left_open", [])
    if left:
        terminalreporter.write_line(f"FAILED: {len(left)} files left open by the tests: "
                                    + ", ".join(left[:30]), red=True)
