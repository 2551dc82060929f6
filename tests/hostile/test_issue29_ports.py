"""Issue 29's cases of the board and port layer, one named regression each: the values
of a ``sim://`` or ``simavr://`` URL (one parser for both, every value checked before a
board is made, a file written or a harness spawned), repeated faults, fault counts past
the harness's 32 bits, ``robot manual --seconds``, and ``serve --board`` checked at start.

Every CLI case runs through :class:`tests.hostile.harness.Workspace` (exit code, one
line, nothing changed, no side file, foreign files byte for byte)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from crplan.errors import ParameterError
from crplan.hardware.errors import HardwareError, PortURLError
from crplan.hardware.faults import MAX_COUNT, parse_faults
from crplan.hardware.ports import open_port, parse_board_url
from crplan.hardware.simavr_board import unavailable
from tests.hostile.harness import Workspace, snapshot

ARM = ["--db", "fleet.db", "--robot", "arm"]
#: Where the store's robot ``arm`` is (its recorded motor positions): a board started
#: there is in sync with it.
ARM_AT = "-210,280,-140,350"
DEMO = ["robot", "demo", "--db", "new.db", "--robot", "r", "--start", "50,47", "--goal",
        "3,14", "--json"]


def status(url: str) -> list[str]:
    return ["robot", "status", "--port", url, *ARM]


def refused(argv, needle, setup=None):
    """``argv`` in a fresh workspace: exit 2, one line naming ``needle``, nothing
    changed or created (the harness's promises)."""
    with Workspace() as ws:
        if setup is not None:
            setup(ws.root)
            ws.before = snapshot(ws.root)
        r = ws.cli(argv)
        ws.check(r, argv)
        assert r.code == 2 and needle in r.err, (argv, r.code, r.err)
        return r


# ------------------------------------------------------------- 1. URL values
URL_CASES = {
    "seed-word": ("sim://?seed=abc", "seed='abc'"),
    "seed-negative": ("sim://?seed=-5", "seed='-5'"),
    "seed-huge-float": ("sim://?seed=1e400", "seed='1e400'"),
    "seed-nan": ("sim://?seed=nan", "seed='nan'"),
    "seed-past-64-bits": (f"sim://?seed={2**63}", "0..9223372036854775807"),
    "seed-empty": ("sim://?seed=", "seed= has no value"),
    "seed-no-equals": ("sim://?seed", "seed= has no value"),
    "state-empty": ("sim://?state=", "state= has no value"),
    "start-words": ("sim://?start=a,b", "start='a,b'"),
    "start-nan": ("sim://?start=nan,0,0,0", "start='nan,0,0,0'"),
    "start-three": ("sim://?start=1,2,3", "expected 2, 4, 6 or 8 whole numbers -350..350"),
    "start-nine": ("sim://?start=0,0,0,0,0,0,0,0,0", "expected 2, 4, 6 or 8 whole numbers"),
    "start-out-of-range": ("sim://?start=99999,0,0,0", "expected 2, 4, 6 or 8 whole numbers"),
    "simavr-start-three": ("simavr://?start=1,2,3",
                           "expected 2, 4, 6 or 8 whole numbers -350..350"),
    "simavr-start-out-of-range": ("simavr://?start=99999,0,0,0", "expected 2, 4, 6 or 8"),
    "simavr-seed-word": ("simavr://?seed=abc", "seed='abc'"),
    "simavr-seed-empty": ("simavr://?seed=", "seed= has no value"),
    "simavr-state-empty": ("simavr://?state=", "state= has no value"),
    "speed-word": ("simavr://?speed=abc", "speed='abc'"),
    "speed-negative": ("simavr://?speed=-1", "speed='-1'"),
    "speed-nan": ("simavr://?speed=nan", "speed='nan'"),
    "speed-inf": ("simavr://?speed=inf", "speed='inf'"),
    "speed-too-slow-to-answer": ("simavr://?speed=0.001", "0 (as fast as it runs) or 0.1"),
    "speed-on-sim": ("sim://?speed=2", "speed= is for simavr://"),
    "unknown-key": ("sim://?sed=1", "unknown key 'sed'"),
    "simavr-unknown-key": ("simavr://?Seed=1", "unknown key 'Seed'"),
    "repeated-seed": ("sim://?seed=1&seed=2", "seed= is given twice"),
    "repeated-state": ("simavr://?state=a&state=b", "state= is given twice"),
    "repeated-reset": ("sim://?reset=1&reset=2", "reset is given once"),
    "repeated-uart-drop": ("simavr://?uart-drop=0.1&uart-drop=0.2", "uart-drop is given once"),
    "one-activation-twice": ("sim://?lost-steps=1:1:2:5&lost-steps=1:1:2:9",
                             "has this fault already"),
    "reset-past-32-bits": (f"sim://?reset={2**32}", f"1..{MAX_COUNT}"),
    "simavr-reset-past-32-bits": (f"simavr://?reset={MAX_COUNT + 1}", f"1..{MAX_COUNT}"),
    "lost-steps-past-32-bits": (f"sim://?lost-steps=1:1:1:{2**32 + 5}", f"1..{MAX_COUNT}"),
    "fault-empty": ("sim://?uart-drop=", "uart-drop= has no value"),
    "simavr-two-lost-steps": ("simavr://?lost-steps=1:1:1:2&lost-steps=1:2:1:2",
                              "at most one lost-steps"),
    "simavr-host-kill-without-state": ("simavr://?host-kill=2", "only a board that outlives"),
    "host-kill-without-state": ("sim://?host-kill=1", "only a board that outlives it"),
    "state-folder-missing": ("sim://?state=nowhere/b.json", "does not exist"),
    "simavr-state-folder-missing": ("simavr://?state=nowhere/h", "does not exist"),
    "state-device": ("sim://?state=/dev/null", "is a device"),
    "state-folder": ("sim://?state=sub", "is a directory"),
    "simavr-state-device": ("simavr://?state=/dev/null", "is a device"),
    "simavr-state-folder": ("simavr://?state=sub", "is a directory"),
    "simavr-log-fifo": ("simavr://?state=h", "h.log is a FIFO"),
}


@pytest.mark.parametrize("name", list(URL_CASES))
def test_a_bad_url_value_is_one_line_and_nothing_is_made(name):
    url, needle = URL_CASES[name]
    setup = (lambda root: os.mkfifo(root / "h.log")) if name == "simavr-log-fifo" else None
    r = refused(status(url), needle, setup)
    assert "argument --port" in r.err  # refused while reading the command line


@pytest.mark.parametrize("name", ["seed-word", "start-three", "speed-inf", "unknown-key",
                                  "repeated-seed", "simavr-start-out-of-range"])
def test_the_api_refuses_the_same_values_before_opening(name):
    url, needle = URL_CASES[name]
    with pytest.raises(PortURLError) as err:
        open_port(url)
    assert needle in str(err.value) and "\n" not in str(err.value)
    # bad input (exit 2) that callers catching a port's failure to open also catch
    assert isinstance(err.value, ParameterError) and isinstance(err.value, HardwareError)
    assert err.value.exit_code == 2


def _harnesses_of(path: Path) -> list[int]:
    """Processes whose command line names ``path`` (a simavr harness of it)."""
    found = []
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            try:
                line = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            except OSError:
                continue
            if str(path) in line and "harness" in line:
                found.append(int(proc.name))
    return found


def test_a_simavr_state_that_is_a_folder_spawns_no_harness(tmp_path):
    folder = tmp_path / "board.d"
    folder.mkdir()
    with pytest.raises(PortURLError, match="is a directory"):
        open_port(f"simavr://?state={folder}&speed=0")
    assert _harnesses_of(folder) == [] and list(folder.iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["board.d"]


def test_simavr_values_are_refused_even_where_the_firmware_is_not_built(monkeypatch):
    monkeypatch.setenv("CRPLAN_FIRMWARE_DIR", "/nonexistent-firmware")
    with pytest.raises(PortURLError, match="start='1,2,3'"):
        open_port("simavr://?start=1,2,3")
    with pytest.raises(HardwareError, match="make firmware"):  # a good URL: the board's
        open_port("simavr://?start=1,2,3,4")


def test_good_urls_are_read_whole():
    board = parse_board_url("sim://demo?seed=7&start=0,70,-140,350&uart-drop=0.02&"
                            "lost-steps=1:1:2:5&lost-steps=2:2:1:3&reset=4&")
    assert (board.kind, board.seed, board.start) == ("sim", 7, (0, 70, -140, 350))
    assert board.faults.lost_steps == ((0, 2, 5), (3, 1, 3)) and board.faults.reset == 4
    assert board.faults == parse_faults(board.faults.specs())
    avr = parse_board_url("simavr://?speed=0&state=%2Ftmp%2Fh%20x&seed=18446744&"
                          f"reset={MAX_COUNT}")
    assert (avr.speed, str(avr.state), avr.faults.reset) == (0.0, "/tmp/h x", MAX_COUNT)


def test_a_good_url_still_drives_the_board():
    with Workspace() as ws:
        argv = status(f"sim://?seed=3&start={ARM_AT}&uart-drop=0.01")
        r = ws.cli(argv)
        ws.check(r, argv)
        assert r.code == 0 and "in sync" in r.out, r.err


# ------------------------------------------------------------- 2. faults
def _demo(ws, *extra):
    argv = [*DEMO, *extra]
    r = ws.cli(argv)
    ws.check(r, argv, may_change=["new.db"])
    return r


@pytest.mark.parametrize("faults, needle", [
    (["--fault", "reset=2", "--fault", "reset=3"], "reset is given once ('reset=2' already)"),
    (["--fault", "host-kill=1", "--fault", "host-kill=9"], "host-kill is given once"),
    (["--fault", "uart-corrupt=0.1", "--fault", "uart-corrupt=0.1"], "given once"),
    (["--fault", "lost-steps=1:1:1:2", "--fault", "lost-steps=1:1:1:3"], "already"),
    (["--fault", "encoder-misread=1:1:1", "--fault", "encoder-misread=1:1:1"], "already"),
    (["--fault", f"reset={2**32}"], f"1..{MAX_COUNT}"),
    (["--fault", f"encoder-misread=1:1:{MAX_COUNT + 1}"], f"1..{MAX_COUNT}"),
    (["--fault", "reset=2", "--port", "sim://?reset=5"], "reset is given once"),
    (["--fault", "reset=2", "--port", "/dev/ttyS97"], "only a simulated board"),
])
def test_a_repeated_fault_of_one_kind_is_refused_in_one_line(faults, needle):
    refused([*DEMO, *faults], needle)
    assert not Path("/dev/ttyS97").exists()


@pytest.mark.parametrize("how", ["fault", "url"])
def test_repeated_lost_steps_on_two_motors_both_act(how):
    """The URL's query was a dict: of two lost-steps only the last acted."""
    specs = ["lost-steps=1:1:1:2", "lost-steps=1:2:1:1"]  # within the encoders' tolerance
    extra = ([a for s in specs for a in ("--fault", s)] if how == "fault"
             else ["--port", "sim://demo?seed=1&" + "&".join(specs)])
    with Workspace() as ws:
        r = _demo(ws, *extra)
        assert r.code == 0, r.err
        data = json.loads(r.out)
    planned, pulses = data["planned_steps"][0], data["pulses"][0]
    # each motor lost its own count of pulses (the dict's last alone: one motor only)
    assert (planned[0] - pulses[0], planned[1] - pulses[1]) == (2, 1), data


# ------------------------------------------------------------- 3. robot manual
@pytest.mark.parametrize("seconds", ["-5", "nan", "inf", "1e308", "0", "-0", "abc", "3601"])
def test_manual_seconds_out_of_range_are_one_line(seconds):
    argv = ["robot", "manual", "--port", f"sim://?start={ARM_AT}", *ARM,
            "--seconds", seconds]
    refused(argv, "expected seconds, more than 0 and at most 3600")


def test_manual_for_a_short_while_still_runs():
    argv = ["robot", "manual", "--port", f"sim://?start={ARM_AT}", *ARM, "--seconds", "0.2",
            "--json"]
    with Workspace() as ws:
        r = ws.cli(argv)
        ws.check(r, argv, may_change=["fleet.db"])
        assert r.code == 0 and json.loads(r.out)["manual_moves"] == 0, r.err


# ------------------------------------------------------------- 4. serve --board
@pytest.mark.parametrize("board, needle", [
    ("sim://?seed=abc", "seed='abc'"),
    ("simavr://?speed=nan", "speed='nan'"),
    ("sim://?state=sub", "is a directory"),
    ("sim://?bogus=1", "unknown key"),
    ("/dev/ttyNOSUCH9", "no such device"),
    ("", "expected a device"),
])
def test_serve_checks_its_board_before_the_store_or_a_socket(board, needle):
    """In process: a check that passed would listen on the port and serve (port 1 here,
    and the case's time limit, would show it)."""
    r = refused(["serve", "--db", "new.db", "--port", "1", "--board", board], needle)
    assert "serving" not in r.err


def test_the_app_refuses_a_bad_board_before_its_store(tmp_path):
    from crplan.web.server import create_app

    with pytest.raises(PortURLError, match="seed='abc'"):
        create_app(tmp_path / "app.db", board="sim://?seed=abc")
    assert list(tmp_path.iterdir()) == []


def test_plan_execute_checks_its_port_before_the_store():
    refused(["plan", *ARM, "--goal", "3,14", "--execute", "--port", "sim://?start=1,2,3"],
            "start='1,2,3'")


@pytest.mark.skipif(unavailable() is not None, reason="the firmware is not built")
def test_a_good_simavr_url_still_opens():
    port = open_port("simavr://?speed=0&seed=2&uart-drop=0.01&reset=3", start=[0, 0, 0, 0])
    try:
        assert port.harness_counts()["shaft"] == [0] * 8
    finally:
        port.close()
