"""What a result records it was computed with (:mod:`crplan.provenance`): in
``manifest.json``, the benchmarks' output and every study row; a study refuses workers
that differ."""

from __future__ import annotations

import platform
import shutil
import subprocess

import numpy as np
import pytest

from crplan import __version__, source_digest
from crplan.errors import ParameterError
from crplan.provenance import KEYS, LIBRARIES, differences, git_state, provenance

needs_git = pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")


def _git(folder, *args):
    return subprocess.run(["git", "-C", str(folder), *args], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_provenance_names_versions_and_source():
    p = provenance()
    assert list(p) == list(KEYS)
    assert p["crplan"] == __version__ and p["crplan_source"] == source_digest()
    assert p["python"] == platform.python_version() and p["numpy"] == np.__version__
    import llvmlite
    import numba
    import scipy

    assert (p["scipy"], p["numba"], p["llvmlite"]) == (
        scipy.__version__, numba.__version__, llvmlite.__version__)
    assert all(isinstance(p[name], str) for name in LIBRARIES)  # all installed here
    p["numpy"] = "changed"
    assert provenance()["numpy"] == np.__version__  # each call a new dict


@needs_git
def test_git_state_of_a_checkout_an_edit_and_no_checkout(tmp_path):
    repo, package = tmp_path / "repo", tmp_path / "repo" / "pkg"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("x = 1\n")
    assert git_state(str(package)) == (None, None)  # not in a checkout
    _git(repo, "init", "-q")
    assert git_state(str(package)) == (None, None)  # in one, but not tracked
    _git(repo, "add", ".")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "one")
    commit = _git(repo, "rev-parse", "HEAD")
    assert git_state(str(package)) == (commit, False)
    (package / "__init__.py").write_text("x = 2\n")
    assert git_state(str(package)) == (commit, True)


def test_differences_name_each_key_and_a_commit_only_where_both_know_it():
    mine = provenance()
    assert differences(dict(mine), mine) == []
    other = {**mine, "numba": "0.1", "python": "3.0.0", "git_dirty": not mine["git_dirty"]}
    assert differences(other, mine) == [f"python 3.0.0 != {mine['python']}",
                                        f"numba 0.1 != {mine['numba']}"]
    a, b = {**mine, "git_commit": "a" * 40}, {**mine, "git_commit": "b" * 40}
    assert differences(a, b) == [f"git_commit {'a' * 12} != {'b' * 12}"]
    assert differences({**a, "git_commit": None}, b) == []  # e.g. a worker from a wheel
    assert differences({**mine, "scipy": None}, mine) == [f"scipy none != {mine['scipy']}"]


class _Client:
    """Answers as ``distributed.Client.run(f, on_error="return")`` does."""

    def __init__(self, answers):
        self.answers = answers

    def run(self, function, on_error):
        from crplan.experiments.study.runner import worker_version

        assert function is worker_version and on_error == "return"
        return self.answers


def test_workers_that_differ_in_commit_or_libraries_are_refused_in_one_line():
    from crplan.experiments.study.runner import check_workers, worker_version

    mine = worker_version()
    assert mine == provenance()
    assert check_workers(_Client({"tcp://a:1": mine, "tcp://b:1": dict(mine)})) == 2
    cases = {
        "numpy": ({**mine, "numpy": "1.26.0"}, f"numpy 1.26.0 != {mine['numpy']}"),
        "commit": ({**mine, "git_commit": "0" * 40, "crplan_source": "f" * 20},
                   f"crplan_source {'f' * 20} != {mine['crplan_source']}"),
        "dask": ({**mine, "dask": None}, f"dask none != {mine['dask']}"),
    }
    for other, differs in cases.values():
        with pytest.raises(ParameterError) as info:
            check_workers(_Client({"tcp://a:1": mine, "tcp://b:1": other}))
        message = str(info.value)
        assert "\n" not in message and message.startswith(
            "worker tcp://b:1 differs from this client (worker != client): ")
        assert differs in message and "install the same crplan commit" in message
    if mine["git_commit"]:  # a checkout here: the commit alone is compared too
        with pytest.raises(ParameterError, match=r"git_commit 000000000000 != "):
            check_workers(_Client({"tcp://a:1": {**mine, "git_commit": "0" * 40}}))
    # a worker of crplan before 0.2.0 answers its version alone
    with pytest.raises(ParameterError, match=rf"worker tcp://a:1 runs crplan 0\.1\.0, this "
                                             rf"client {__version__}: install the same"):
        check_workers(_Client({"tcp://a:1": "0.1.0"}))


def test_a_study_row_records_what_it_ran_with(tmp_path):
    from crplan.experiments.study.runner import run_cell
    from crplan.experiments.study.spec import parse_spec
    from crplan.experiments.study.store import PROVENANCE_COLUMNS, StudyFolder, row_schema

    spec = parse_spec('[study]\nkind = "lifetime"\nname = "p"\n[grid]\nplanner = ["astar"]\n'
                      '[fixed]\ncombination = 1\nenv = 2\nsections = 1\ntasks = 2\n')
    folder = StudyFolder.create_or_resume(tmp_path, spec)
    cell = folder.cells[0]
    folder.write(run_cell(spec.kind, cell["cell_id"], cell["params"], spec.name))
    (row,) = folder.rows()
    p = provenance()
    assert {column: row[column] for column in PROVENANCE_COLUMNS} == {
        column: p[key] for column, key in PROVENANCE_COLUMNS.items()}
    assert set(PROVENANCE_COLUMNS) <= set(row_schema("plan").names)


def test_the_manifest_and_the_bench_output_record_it():
    from crplan.experiments.bench import machine
    from crplan.experiments.paper import Settings
    from crplan.experiments.reproduce import make_manifest

    assert make_manifest(Settings(), 1, {})["provenance"] == provenance()
    assert machine()["provenance"] == provenance()
