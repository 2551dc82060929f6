"""Ports and boards as a host finds them (issue 25): one host per board, the Python
board's state file (JSON, atomic, refused unless it is one), a frozen board, encoders that
cannot be read. Synchronised on events (a line from a child, a frame, a flag), never on
sleeps; bounds are in the port's clock (simulated for ``sim://``)."""

from __future__ import annotations

import json
import os
import pickle
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from crplan.hardware import protocol as P
from crplan.hardware import sim_board
from crplan.hardware.driver import POLL_S, BoardDriver
from crplan.hardware.errors import EncoderError, HardwareError, LinkStalled, PortBusy
from crplan.hardware.ports import SerialPort, open_port
from crplan.hardware.sim_board import SimPort
from crplan.hardware.simavr_board import unavailable

SRC = str(Path(__file__).resolve().parents[2] / "src")


def _child(code: str) -> subprocess.Popen[str]:
    """A host in another process: ``code`` runs with crplan importable; it talks on its
    stdout and waits on its stdin."""
    env = {**os.environ, "PYTHONPATH": SRC}
    return subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


#: Board motors 4..7 (sections 3 and 4): at 0 where a test gives the first four.
OFF = [0, 0, 0, 0]


def _moved_board(url: str) -> BoardDriver:
    driver = BoardDriver(open_port(url, start=[0, 70, -140, 350])).connect()
    driver.home()
    assert driver.command("MOVE", act=1, motor=0, target=35) == P.OK
    driver.wait_for(lambda: 1 in driver.done, "DONE 1")
    return driver


# ------------------------------------------------------------------ the state file
def test_state_file_is_json_and_the_board_lives_on_in_it(tmp_path):
    state = tmp_path / "board.json"
    driver = _moved_board(f"sim://?state={state}")
    driver.close()
    data = json.loads(state.read_text())
    assert (data["format"], data["version"]) == ("crplan-sim-board", 2)
    assert data["machine"]["shaft"] == data["firmware"]["pos"] == [35, 70, -140, 350, *OFF]
    again = BoardDriver(open_port(f"sim://?state={state}")).connect()
    st = again.status()
    assert st["homed"] and st["encoders"] == st["positions"] == [35, 70, -140, 350, *OFF]
    assert again.port.harness_counts()["pulses"] == [35, 0, 0, 0, *OFF]
    again.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["board.json", "board.json.lock"]


class _Evil:
    """A pickle that, loaded, creates a file (any code could run instead)."""

    def __init__(self, target: Path) -> None:
        self.target = target

    def __reduce__(self):
        return (open, (str(self.target), "w"))


def test_a_crafted_pickle_in_state_cannot_run_code(tmp_path):
    state, marker = tmp_path / "board.pkl", tmp_path / "pwned"
    state.write_bytes(pickle.dumps(_Evil(marker)))
    before = state.read_bytes()
    with pytest.raises(HardwareError, match="not a Python board's state") as err:
        open_port(f"sim://?state={state}")
    assert not marker.exists() and state.read_bytes() == before
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("kind", ["/dev/null", "fifo", "directory"])
def test_a_state_path_that_is_not_a_regular_file_is_refused_unchanged(tmp_path, kind):
    if kind == "fifo":
        path = tmp_path / "board.fifo"
        os.mkfifo(path)
    elif kind == "directory":
        path = tmp_path / "board.d"
        path.mkdir()
    else:
        path = Path(kind)
    before = sorted(tmp_path.iterdir())
    with pytest.raises(HardwareError, match="expected a regular file") as err:
        open_port(f"sim://?state={path}")
    assert "\n" not in str(err.value)
    assert sorted(tmp_path.iterdir()) == before  # no lock file, no temporary file
    if kind == "directory":
        assert list(path.iterdir()) == []
    if kind == "/dev/null":
        assert Path("/dev/null").is_char_device() and Path("/dev/null").read_bytes() == b""


def _valid_state(tmp_path: Path) -> bytes:
    source = tmp_path / "source.json"
    _moved_board(f"sim://?state={source}").close()
    return source.read_bytes()


@pytest.mark.parametrize("damage, why", [
    (lambda good: b"", "empty"),
    (lambda good: good[:len(good) // 2], "not JSON"),
    (lambda good: b"\x80\x04\x95junk", "not JSON"),
    (lambda good: b'{"hello": "world"}', "format"),
    (lambda good: good.replace(b'"version":2', b'"version":7'), "version 7"),
    (lambda good: good.replace(b'"version":2', b'"version":1'), "version 1"),  # 4 motors
    (lambda good: good.replace(b'"shaft":[', b'"shaft":["x",'), "machine.shaft"),
    (lambda good: b"[1, 2, 3]", "not an object"),
])
def test_a_corrupt_or_foreign_state_file_is_one_line_and_unchanged(tmp_path, damage, why):
    state = tmp_path / "board.json"
    state.write_bytes(damage(_valid_state(tmp_path)))
    before = state.read_bytes()
    with pytest.raises(HardwareError, match="not a Python board's state") as err:
        open_port(f"sim://?state={state}")
    assert why in str(err.value) and "\n" not in str(err.value)
    assert state.read_bytes() == before
    assert not (tmp_path / "board.json.lock").exists()  # refused before the lock


def test_an_unwritable_folder_is_refused_before_the_board_moves(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        if os.access(folder, os.W_OK):  # pragma: no cover - root writes anywhere
            pytest.skip("running as root: a read-only folder is writable")
        with pytest.raises(HardwareError, match="lock file") as err:
            open_port(f"sim://?state={folder / 'board.json'}")
        assert "\n" not in str(err.value) and list(folder.iterdir()) == []
    finally:
        folder.chmod(0o700)


HOST_KILLED = """
import sys
from crplan.hardware.driver import BoardDriver
from crplan.hardware.ports import open_port
driver = BoardDriver(open_port(sys.argv[1], start=[0, 0, 0, 0])).connect()
driver.home()
driver.command("MOVE", act=1, motor=0, target=70)
driver.command("MOVE", act=2, motor=1, target=70)
driver.wait_for(lambda: 2 in driver.done, "DONE 2", timeout=30)
print("not killed")
"""


def test_a_host_killed_by_the_board_leaves_the_state_it_reached(tmp_path):
    """host-kill=2: SIGKILL after 35 pulses of activation 2. The state file holds those
    pulses; the next host finds the board there and it finishes the activation."""
    state = tmp_path / "board.json"
    url = f"sim://?state={state}&host-kill=2"
    child = subprocess.run([sys.executable, "-c", HOST_KILLED, url], capture_output=True,
                           text=True, env={**os.environ, "PYTHONPATH": SRC}, timeout=120)
    assert child.returncode == -signal.SIGKILL, child.stderr
    data = json.loads(state.read_text())
    assert data["machine"]["pulses"] == data["machine"]["shaft"] == [70, 35, 0, 0, *OFF]
    assert data["firmware"]["pos"] == [70, 35, 0, 0, *OFF]
    assert data["firmware"]["current"]["act"] == 2 and data["firmware"]["current"]["done"] == 35
    driver = BoardDriver(open_port(f"sim://?state={state}")).connect()
    assert driver.wait_idle()["encoders"] == [70, 70, 0, 0, *OFF]
    assert driver.port.harness_counts()["pulses"] == [70, 70, 0, 0, *OFF]
    driver.close()


KEEPS_MOVING = """
import sys
from crplan.hardware.driver import BoardDriver
from crplan.hardware.ports import open_port
driver = BoardDriver(open_port(sys.argv[1], start=[0, 0, 0, 0])).connect()
driver.home()
act = 0
while True:
    act += 1
    # each act 20 steps: motors 1..3 between 0 and 20, motor 0 between 0 and -20
    target = (20 if act % 8 < 4 else 0) - (20 if act % 4 == 0 else 0)
    driver.command("MOVE", act=act, motor=act % 4, target=target)
    driver.wait_for(lambda: act in driver.done, "DONE", timeout=30)
    print(act, *driver.done[act].values(), flush=True)
"""


def test_a_host_sigkilled_from_outside_leaves_what_the_board_did(tmp_path):
    """A host killed (SIGKILL, from the test) while it drives the board: the state file
    is whole and holds at least everything the host had been told (its DONE reports),
    and the machine's shafts, pulses and the firmware's counts agree."""
    state = tmp_path / "board.json"
    child = _child(KEEPS_MOVING.replace("sys.argv[1]", repr(f"sim://?state={state}")))
    assert child.stdout is not None
    reports = [child.stdout.readline().split() for _ in range(11)]
    child.send_signal(signal.SIGKILL)
    child.wait()
    child.stdout.close()
    child.stdin.close()
    child.stderr.close()
    assert child.returncode == -signal.SIGKILL
    data = json.loads(state.read_text())
    machine, firmware = data["machine"], data["firmware"]
    assert firmware["last_act"] >= int(reports[-1][0]) == 11
    assert sum(machine["pulses"]) >= 11 * 20
    assert machine["shaft"] == firmware["pos"]  # no lost steps: what the board counted
    # the board goes on from there for the next host
    driver = BoardDriver(open_port(f"sim://?state={state}")).connect()
    st = driver.wait_idle()
    assert st["encoders"] == st["positions"] == driver.port.harness_counts()["shaft"]
    driver.close()


# ------------------------------------------------------------------ one host per board
def test_a_second_open_of_a_state_board_is_refused_and_changes_nothing(tmp_path):
    state = tmp_path / "board.json"
    url = f"sim://?state={state}"
    first = _moved_board(url)
    before = state.read_bytes()
    with pytest.raises(PortBusy, match="in use by another host") as err:
        open_port(url)
    assert url in str(err.value) and "\n" not in str(err.value)
    assert state.read_bytes() == before
    assert first.command("MOVE", act=2, motor=0, target=0) == P.OK  # the first goes on
    first.wait_for(lambda: 2 in first.done, "DONE 2")
    first.close()
    second = BoardDriver(open_port(url)).connect()  # free once the first has closed
    assert second.status()["encoders"][0] == 0
    second.close()


HOLDS_THE_PORT = """
import sys
from crplan.hardware.ports import open_port
port = open_port(sys.argv[1])
print("locked", flush=True)
sys.stdin.readline()
port.close()
"""


def test_a_second_host_process_is_refused(tmp_path):
    state = tmp_path / "board.json"
    url = f"sim://?state={state}"
    child = _child(HOLDS_THE_PORT.replace("sys.argv[1]", repr(url)))
    assert child.stdout is not None and child.stdin is not None
    try:
        assert child.stdout.readline().strip() == "locked"
        before = state.read_bytes()
        with pytest.raises(PortBusy, match="in use by another host"):
            open_port(url)
        assert state.read_bytes() == before
    finally:
        child.stdin.write("\n")
        child.stdin.close()
        assert child.wait(60) == 0
        child.stdout.close()
        child.stderr.close()
    open_port(url).close()  # released with the other host


def test_a_serial_device_is_locked_and_a_refused_open_flushes_nothing():
    master, slave = os.openpty()
    try:
        device = os.ttyname(slave)
        first = SerialPort(device)
        os.write(master, b"\x00bytes for the first host\x00")
        with pytest.raises(PortBusy, match=f"device {device} is locked"):
            SerialPort(device)
        got = b""
        for _ in range(100):  # bounded: a read returns as soon as bytes arrive
            got += first.read(1.0)
            if len(got) >= 26:
                break
        assert got == b"\x00bytes for the first host\x00"
        first.close()
        SerialPort(device).close()
    finally:
        os.close(master)
        os.close(slave)


def test_a_second_host_of_a_detached_simavr_board_is_refused(tmp_path):
    if unavailable():
        pytest.skip(f"the simavr board cannot run here: {unavailable()}")
    from crplan.hardware.simavr_board import SimavrPort

    url = f"simavr://?state={tmp_path / 'harness'}&seed=1&speed=0"
    first = BoardDriver(SimavrPort(url)).connect()
    try:
        with pytest.raises(PortBusy, match="in use by another host"):
            SimavrPort(url)
        assert first.status()["boot"] == 1  # the first host's session is untouched
    finally:
        first.port.shutdown()
        first.close()


# ------------------------------------------------------------------ a frozen board
class FrozenPort:
    """A ``sim://`` port whose board stops answering once ``frozen`` is set: bytes to it
    are lost and nothing comes back, while the clock goes on (a stopped harness, a cut
    cable)."""

    def __init__(self, port: SimPort) -> None:
        self.port, self.url, self.frozen = port, port.url, False

    def write(self, data: bytes) -> None:
        if not self.frozen:
            self.port.write(data)

    def read(self, timeout: float) -> bytes:
        if self.frozen:
            self.port.machine.time += timeout
            return b""
        return self.port.read(timeout)

    def now(self) -> float:
        return self.port.now()

    def new_nonce(self) -> int:
        return self.port.new_nonce()

    def close(self) -> None:
        self.port.close()


def _frozen_driver() -> tuple[BoardDriver, FrozenPort]:
    port = FrozenPort(open_port("sim://", start=[0, 0, 0, 0]))
    driver = BoardDriver(port).connect()
    driver.home()
    assert driver.command("MOVE", act=1, motor=0, target=300) == P.OK
    port.frozen = True
    return driver, port


def test_a_frozen_board_ends_the_pumping_with_a_stall_in_bounded_time():
    """The execution loop's way of waiting (pump, pump, ...) with a STATUS in flight:
    resent again and again, but the stall is measured from the last acknowledgement."""
    driver, port = _frozen_driver()
    driver.send("STATUS")
    sent = port.now()
    with pytest.raises(LinkStalled, match="acknowledged nothing") as err:
        while True:
            driver.pump()
    waited = port.now() - sent
    assert driver.stall_timeout < waited <= driver.stall_timeout + 1.0 + POLL_S
    assert driver.link.resends >= 5 and "\n" not in str(err.value)


@pytest.mark.parametrize("operation", ["wait_idle", "checked", "connect", "flush"])
def test_every_driver_operation_on_a_frozen_board_ends_with_an_error(operation):
    driver, port = _frozen_driver()
    start = port.now()
    with pytest.raises(HardwareError, match="frozen or gone|no HELLO|no reply"):
        if operation == "wait_idle":
            driver.wait_idle()
        elif operation == "checked":
            driver.checked("MOVE", act=2, motor=1, target=10)
        elif operation == "connect":
            driver.connect()
        else:
            driver.send("STATUS")
            driver.flush()
    assert port.now() - start <= max(driver.stall_timeout, driver.reply_timeout) + 1.0 + POLL_S


def test_a_stopped_simavr_harness_ends_in_a_stall():
    """The firmware in simavr, its harness stopped (SIGSTOP) mid-move: the host's waiting
    ends with a stall instead of resending to it forever."""
    if unavailable():
        pytest.skip(f"the simavr board cannot run here: {unavailable()}")
    port = open_port("simavr://?seed=1&speed=0", start=[0, 0, 0, 0])
    driver = BoardDriver(port, reply_timeout=3.0, stall_timeout=1.0).connect()
    process = port.process  # type: ignore[attr-defined]
    try:
        driver.home()
        assert driver.command("MOVE", act=1, motor=0, target=300) == P.OK
        process.send_signal(signal.SIGSTOP)
        with pytest.raises(HardwareError, match="frozen or gone|no reply"):
            driver.wait_idle()
    finally:
        process.send_signal(signal.SIGCONT)
        driver.close()


# ------------------------------------------------------------------ encoders
def test_an_unreadable_encoder_is_an_error_never_a_position():
    """An AMT22 whose check bits always fail (board motor 2): the status is an
    EncoderError naming it, homing is refused, nothing reads -32768 as steps."""
    port = open_port("sim://", start=[0, 70, -140, 350])
    machine = port.machine
    good = machine.read_encoder
    machine.read_encoder = lambda m: good(m) ^ (1 << 7) if m == 2 else good(m)
    driver = BoardDriver(port).connect()
    with pytest.raises(EncoderError, match=r"section 2 motor 1 \(board motor 2\)") as err:
        driver.status()
    assert err.value.motors == (2,) and err.value.status["encoders"][2] == P.UNREADABLE
    with pytest.raises(EncoderError):
        driver.wait_idle()
    with pytest.raises(HardwareError, match="board refused HOME"):
        driver.home()
    machine.read_encoder = good  # the encoder reads again: so does the host
    assert driver.status()["encoders"] == [0, 70, -140, 350, *OFF]
    driver.close()


@pytest.mark.parametrize("url, start, shaft", [
    ("sim://", [0, 70, -140, 350], [0, 70, -140, 350, *OFF]),  # two sections' motors
    ("sim://?start=10,-20", None, [10, -20, 0, 0, *OFF]),  # one section
    ("sim://?start=1,2,3,4,5,6", [9, 9], [1, 2, 3, 4, 5, 6, 0, 0]),  # the URL's first
    ("sim://", list(range(-350, 351, 100)), list(range(-350, 351, 100))),  # all eight
])
def test_start_gives_the_first_motors_the_others_at_0(url, start, shaft):
    port = open_port(url, start=start)
    assert port.harness_counts()["shaft"] == shaft
    port.close()


@pytest.mark.parametrize("start", [[], [0] * 10, [0], [0] * 3, [351, 0], [0, -351],
                                   [1.5, 0], [True, 0]])
def test_start_other_than_whole_sections_in_range_is_refused(start):
    with pytest.raises(HardwareError, match=r"expected 2, 4, 6 or 8 whole numbers"):
        open_port("sim://", start=start)


def test_the_state_file_format_is_checked_field_by_field(tmp_path):
    """Every field of a saved state is read back with its type (a round trip of a board
    in mid-activation, its link with frames in flight)."""
    driver, _ = _frozen_driver()
    driver.port.port.machine.firmware.link.send("STATUS")
    machine = driver.port.port.machine
    data = json.loads(json.dumps(sim_board.state_of(machine)))
    again = sim_board.machine_of(data, machine.faults)
    assert sim_board.state_of(again) == sim_board.state_of(machine)
    assert again.firmware.current is not None and again.firmware.link.unacked


@pytest.mark.parametrize("hello, why", [({"motors": 4}, "with 4 motors, this host 4 with 8"),
                                        ({"version": 2}, "version 2 with 8 motors"),
                                        # its MOVE carried steps: a target read as steps
                                        ({"version": 3}, "version 3 with 8 motors, this "
                                                         "host 4")])
def test_a_board_of_another_motor_count_or_version_is_refused_in_one_line(
        monkeypatch, hello, why):
    """HELLO says how many motors the board drives: a board built for 4 motors (or of
    another protocol version: a version-3 board would take MOVE's target for steps) is
    refused at connect, before a command is sent."""
    send_control = P.Link.send_control

    def other_board(link, name, seq=0, **values):
        send_control(link, name, seq, **({**values, **hello} if name == "HELLO" else values))

    port = open_port("sim://")
    monkeypatch.setattr(port.machine.firmware.link, "send_control",
                        other_board.__get__(port.machine.firmware.link))
    with pytest.raises(HardwareError, match=why) as err:
        BoardDriver(port).connect()
    assert "\n" not in str(err.value) and "flash firmware/build/crplan.hex" in str(err.value)
    assert port.machine.pulses == [0] * P.MOTORS
    port.close()
