from __future__ import annotations

import ctypes
import gc
import json
import os
import re
import tempfile
from collections import Counter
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

#: What the session ran, counted where the summary is printed: ``{kind: {key: n}}``.
#: Tests count in their own process (``tally``); the counts travel to the printing
#: process with each test's teardown report (``user_properties``), so they add up the
#: same whether pytest-xdist spreads the tests over workers or not.
TALLIES: dict[str, Counter[str]] = {}
_PENDING: Counter[tuple[str, str]] = Counter()
_TALLY = "crplan-tally"
_CASES = re.compile(r"(\d+) passing, (\d+) failing, and (\d+) invalid")


def tally(kind: str, key: str, n: int = 1) -> None:
    """Count ``n`` more of ``key`` under ``kind`` (e.g. hostile inputs by area); printed
    after the run."""
    _PENDING[(kind, key)] += n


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


#: The slowest test files, collected first (and scheduled so: the Makefile's
#: ``--no-loadscope-reorder``) so that pytest-xdist's workers start on them and end
#: together on small files, instead of one worker running a long file while the other
#: waits; on a cold cache the first ones compile the kernels (reproduce: the planners';
#: the whole-body group: its search), so that the study's child processes, put after
#: them, load the kernels from numba's cache. The order only: every test runs the same
#: wherever it lands. Measured per file with ``--durations=0 -vv`` (docs/decisions.md).
SLOW_FIRST = (
    "experiments/test_reproduce.py", "web/test_scene_view.py", "cli/test_plan_scene.py",
    "planners/test_whole_body.py", "hardware/test_execution.py", "hardware/test_board.py",
    "experiments/test_study.py", "web/test_browser.py", "hostile/test_cli_fuzz.py",
)
#: Collected last: the README walkthrough runs ``crplan`` in subprocesses, whose compiled
#: kernels come from numba's cache where the tests before them have filled it (run early
#: on a cold cache, its commands compiled the whole-body and GA kernels a second time).
SLOW_LAST = ("test_readme_walkthrough.py",)


#: (The study's cells run in child processes: after the reproduce test has compiled the
#: planners' kernels into numba's cache, they load them instead of compiling them again.)
#: Test files that run the whole-body search's compiled kernel in this process, the
#: longest compile of the package (about 20 s on a cold cache): one pytest-xdist group,
#: so that one worker compiles it, once (the Makefile's ``--dist loadgroup``; every other
#: file is a group of its own, as ``--dist loadfile`` would have it). Measured on a cold
#: cache: docs/decisions.md ("A suite in minutes").
KERNEL_GROUPS = {
    "planners/test_whole_body.py": "whole-body",
    "cli/test_plan_scene.py": "whole-body",
    "web/test_scene_view.py": "whole-body",
    "app/test_coupled_one_truth.py": "whole-body",
}


@pytest.hookimpl(tryfirst=True)  # before pytest-xdist reads the groups (older releases
def pytest_collection_modifyitems(session, config, items):  # read them in this hook)
    rank = {name: i for i, name in enumerate(SLOW_FIRST)}
    rank |= {name: len(SLOW_FIRST) + 1 + i for i, name in enumerate(SLOW_LAST)}
    items.sort(key=lambda item: rank.get(
        item.nodeid.split("::")[0].removeprefix("tests/"), len(SLOW_FIRST)))  # stable
    for item in items:
        path = item.nodeid.split("::")[0].removeprefix("tests/")
        item.add_marker(pytest.mark.xdist_group(KERNEL_GROUPS.get(path, path)))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    report = (yield).get_result()
    if report.when != "teardown":
        return
    stats = getattr(item, "hypothesis_statistics", None)  # set by hypothesis's plugin
    if stats:
        tally("hypothesis examples", item.nodeid,
              sum(int(n) for m in _CASES.finditer(stats) for n in m.groups()))
    if _PENDING:
        report.user_properties.append((_TALLY, [[k, key, n] for (k, key), n in _PENDING.items()]))
        _PENDING.clear()


def pytest_runtest_logreport(report):
    for name, value in report.user_properties:
        if name == _TALLY:
            for kind, key, n in value:
                TALLIES.setdefault(kind, Counter())[key] += n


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


@pytest.fixture(scope="session", autouse=True)
def _no_file_left_open():
    """No test leaves a file open (issue 28: unclosed stores). Python 3.11's sqlite3 gives
    no ResourceWarning for a connection never closed, so this asks the OS, once every
    test of this process has run and garbage is collected: what is still open fails the
    run, as an error of the process's last test (a fixture's teardown, so it reaches the
    summary from a pytest-xdist worker as well)."""
    at_start = set(_open_files())
    yield
    gc.collect()
    left = sorted(set(_open_files()) - at_start)
    # the files tests make (stores, state files, locks: under the temporary folder or the
    # checkout); a library's own (matplotlib's fonts under /usr/share) are not ours
    ours = (os.path.realpath(tempfile.gettempdir()) + os.sep,
            os.path.realpath(os.path.dirname(os.path.dirname(__file__))) + os.sep)
    left = [f for f in left if f.startswith(ours) and not f.endswith((".so", ".pyc"))
            and "/site-packages/" not in f and "/.venv/" not in f]
    if left:
        pytest.fail(f"{len(left)} files left open by the tests: " + ", ".join(left[:30]),
                    pytrace=False)


def pytest_terminal_summary(terminalreporter, config):
    examples = TALLIES.get("hypothesis examples")
    if examples:
        profile = settings.get_current_profile_name()
        terminalreporter.write_line(
            f"hypothesis (profile {profile}): {len(examples)} tests, "
            f"{sum(examples.values())} examples")
    # tests/hostile (issue 14's target: >= 300 hostile inputs)
    counts = TALLIES.get("hostile inputs")
    if counts:
        parts = ", ".join(f"{area} {n}" for area, n in sorted(counts.items()))
        terminalreporter.write_line(f"hostile inputs run: {parts}; total {sum(counts.values())}")
    outcomes = TALLIES.get("fuzzed calls")
    if outcomes:
        by: dict[str, list[str]] = {}
        for key, n in sorted(outcomes.items()):
            name, code = key.split("\t")
            by.setdefault(name, []).append(f"exit {code}: {n}")
        terminalreporter.write_line("fuzzed CLI calls: " + "; ".join(
            f"{name} ({', '.join(v)})" for name, v in by.items()))
    for kind, counts in sorted(TALLIES.items()):
        if kind not in ("hypothesis examples", "hostile inputs", "fuzzed calls"):
            terminalreporter.write_line(f"{kind}: " + ", ".join(
                f"{key} {n}" for key, n in sorted(counts.items())))
