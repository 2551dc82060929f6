"""The board's behaviour through the protocol: a conformance suite.

Every test drives a board only through :class:`BoardDriver` (the protocol), and reads the
harness's independent counts (STEP pulses, shafts, activations started). It runs against
each board in ``BOARDS``: the Python board, and the firmware in simavr (skipped, with the
reason, where ``make firmware`` could not build it).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from crplan.hardware import protocol as P
from crplan.hardware.driver import BoardDriver
from crplan.hardware.errors import BoardReset, HardwareError
from crplan.hardware.ports import open_port
from crplan.hardware.simavr_board import unavailable

BOARDS = ["python", "firmware"]
#: Eight motors (four sections), each at its own position, both ends of the range among them.
START = [0, 70, -140, 350, -70, 140, 210, -350]
URLS = {"python": "sim://?seed=3&", "firmware": "simavr://?seed=3&speed=2&"}
#: A reply's wait over a faulted line (s). At 3 % of the bytes flipped and 3 % lost, an
#: 8-motor STATE frame (50 bytes) arrives whole once in about 21 sends (0.94^50 = 0.048),
#: one every 0.2 s of the board's time, and a loaded machine runs the simulated board
#: slower than the wall: the driver's 10 s (a real line's) timed out in 1 of 6 runs at a
#: load of 4. What these tests check is that each command runs once, not how fast.
FAULTED_REPLY_TIMEOUT_S = 60.0


class Board:
    """A driver on a fresh board, plus the harness's counts (not the firmware's)."""

    def __init__(self, kind: str, faults: str = "") -> None:
        if kind == "firmware" and unavailable():
            pytest.skip(f"the simavr board cannot run here: {unavailable()}")
        self.kind = kind
        self.port = open_port(URLS[kind] + faults, start=START)
        self.driver = BoardDriver(self.port, **(
            {"reply_timeout": FAULTED_REPLY_TIMEOUT_S} if faults else {})).connect()

    def counts(self) -> dict:
        return self.port.harness_counts()

    @property
    def pulses(self) -> list[int]:
        return self.counts()["pulses"]

    @property
    def shaft(self) -> list[int]:
        return self.counts()["shaft"]

    def move(self, act: int, motor: int, target: int) -> int:
        """MOVE ``motor`` to ``target`` (steps from straight up); the board's reply."""
        return self.driver.command("MOVE", act=act, motor=motor, target=target)

    def finish(self, act: int) -> dict[str, int]:
        self.driver.wait_for(lambda: act in self.driver.done, f"DONE {act}", timeout=30)
        return self.driver.done[act]

    def close(self) -> None:
        self.driver.close()


@pytest.fixture(params=BOARDS)
def kind(request):
    return request.param


@pytest.fixture
def board(kind):
    b = Board(kind)
    yield b
    b.close()


@pytest.fixture
def make(kind):
    made = []

    def _make(faults: str) -> Board:
        made.append(Board(kind, faults))
        return made[-1]

    yield _make
    for b in made:
        b.close()


def test_status_reads_the_encoders(board):
    st = board.driver.status()
    assert st["encoders"] == START and not st["homed"] and not st["moving"]
    assert st["alarm"] is None and st["boot"] == 1


def test_moves_need_homing_then_report_encoders(board):
    assert board.move(1, 0, 70) == P.E_NOT_HOMED
    board.driver.home()
    assert board.driver.status()["positions"] == START
    assert board.move(2, 0, 70) == P.OK
    report = board.finish(2)
    assert report["result"] == P.DONE_OK and report["steps"] == 70
    assert [report[f"enc{i}"] for i in range(P.MOTORS)] == [70, *START[1:]]
    assert board.pulses == [70] + [0] * 7
    assert board.shaft == [70, *START[1:]]


def test_range_enforced_on_the_target(board):
    """The range is the target's, whatever the motor's position: a target beyond
    +-HALF_RANGE is refused (E_RANGE) and drives nothing; one queued behind another move
    of its motor is driven from where that one ends."""
    board.driver.home()
    for act, motor, target in [(1, 3, 351), (2, 7, -351), (3, 0, P.HALF_RANGE + 1),
                               (4, 0, -0x8000), (5, 0, 0x7FFF)]:
        assert board.move(act, motor, target) == P.E_RANGE, target
    assert board.driver.status()["queue_free"] == 8 and board.pulses == [0] * P.MOTORS
    assert board.move(6, 1, 270) == P.OK  # 70 -> 270
    assert board.move(7, 1, 370) == P.E_RANGE
    assert board.move(8, 1, 350) == P.OK  # from the queued 270: 80 steps, to exactly 350
    assert board.finish(8)["steps"] == 80
    assert board.shaft[1] == 350 and board.pulses[1] == 280
    assert board.move(9, 3, -P.HALF_RANGE) == P.OK  # the other end: 700 steps
    assert board.finish(9)["steps"] == -700 and board.shaft[3] == -350


def test_one_motor_at_a_time_in_order(board):
    board.driver.home()
    for act, (motor, target) in enumerate([(0, 35), (1, 35), (0, 0)], start=1):
        assert board.move(act, motor, target) == P.OK
    board.finish(3)
    done = board.driver.done
    assert [done[a]["enc0"] for a in (1, 2, 3)] == [35, 35, 0]
    assert [done[a]["enc1"] for a in (1, 2, 3)] == [70, 35, 35]


def test_lost_steps_latch_an_alarm_cleared_only_after_homing(make):
    b = make("lost-steps=1:1:1:20")
    b.driver.home()
    assert b.move(1, 0, 70) == P.OK and b.move(2, 1, 140) == P.OK
    report = b.finish(1)
    assert report["result"] == P.DONE_ALARM and report["enc0"] == 50
    assert b.finish(2)["result"] == P.DONE_CANCELLED  # the queue is dropped
    assert b.pulses == [70] + [0] * 7
    assert b.driver.status()["alarm"] == P.ALARMS[P.A_ENCODER_DISAGREES]
    assert b.move(3, 0, 60) == P.E_ALARM
    assert b.driver.command("CLEAR") == P.E_NOT_HOMED
    b.driver.home()
    b.driver.clear()
    assert b.driver.status()["positions"][0] == 50
    assert b.move(4, 0, 60) == P.OK
    report = b.finish(4)
    assert report["result"] == P.DONE_OK and report["steps"] == 10 and report["enc0"] == 60


def test_steps_lost_within_the_tolerance_are_made_up_by_the_next_move(make):
    """Two steps lost (the tolerance) end the activation as done, the encoder two short;
    the board takes the encoder as the motor's position, so its next MOVE of that motor
    ends exactly at its target on the encoder, and the board's count agrees."""
    b = make(f"lost-steps=1:1:1:{P.POSITION_TOLERANCE_STEPS}")
    b.driver.home()
    assert b.move(1, 0, 70) == P.OK
    first = b.finish(1)
    assert first["result"] == P.DONE_OK and first["steps"] == 70 and first["enc0"] == 68
    st = b.driver.status()
    assert st["positions"][0] == st["encoders"][0] == 68
    assert b.move(2, 0, 140) == P.OK  # from the encoder's 68: 72 steps
    second = b.finish(2)
    assert second["result"] == P.DONE_OK and second["steps"] == 72
    assert second["enc0"] == 140 == b.shaft[0] and b.pulses[0] == 142
    assert b.move(3, 0, 0) == P.OK and b.finish(3)["enc0"] == 0  # and back: no loss now
    st = b.driver.status()
    assert st["positions"] == st["encoders"] == b.shaft == START


def test_a_move_to_where_the_motor_is_reports_done_at_once(board):
    """A target the motor is at already (a MOVE sent twice, say) is an activation of 0
    steps: no pulse, no activation for the harness, DONE at once with 0 steps, in order
    with the others, so every act is accounted for; it never drives twice the
    distance."""
    board.driver.home()
    assert board.move(1, 0, START[0]) == P.OK
    report = board.finish(1)
    assert report["result"] == P.DONE_OK and report["steps"] == 0 and report["enc0"] == 0
    assert board.counts()["activations"] == [0] * P.MOTORS and board.pulses == [0] * 8
    for act in (2, 3):  # the same target twice, queued: the second is at it already
        assert board.move(act, 1, START[1] + 35) == P.OK
    assert board.move(4, 2, START[2] + 35) == P.OK
    board.finish(4)
    done = board.driver.done
    assert [done[a]["steps"] for a in (2, 3, 4)] == [35, 0, 35]
    assert all(done[a]["result"] == P.DONE_OK for a in (2, 3, 4))
    assert board.pulses[:3] == [0, 35, 35] and board.shaft[1] == START[1] + 35
    assert board.counts()["activations"][:3] == [0, 1, 1]


def test_encoder_check_bits(make):
    b = make("encoder-misread=1:2:1")
    b.driver.home()
    b.move(1, 1, START[1] + 35)
    assert b.finish(1)["result"] == P.DONE_ALARM
    assert b.driver.status()["alarm"] == P.ALARMS[P.A_CHECK_BITS]


def test_stop_halts_now_and_drops_the_queue(board):
    board.driver.home()
    for act in (1, 2, 3):
        board.move(act, 0, 300 if act == 1 else 300 - 10 * (act - 1))
    board.driver.wait_for(lambda: board.pulses[0] >= 20, "motion", timeout=10)
    board.driver.stop()
    first = board.finish(1)
    assert first["result"] == P.DONE_STOPPED and 20 <= first["steps"] < 300
    assert board.finish(3)["result"] == P.DONE_CANCELLED
    assert board.shaft[0] == first["steps"] == board.pulses[0]
    assert board.move(4, 0, 5) == P.E_STOPPED
    board.driver.clear()
    assert board.move(5, 0, 0) == P.OK  # back from where it stopped
    assert board.finish(5)["steps"] == -first["steps"] and board.shaft[0] == 0


def test_reset_is_seen_and_the_session_reopened(make):
    b = make("reset=1")
    b.driver.home()
    b.move(1, 2, 0)  # from -140
    with pytest.raises(BoardReset):
        b.driver.wait_for(lambda: 1 in b.driver.done, "DONE 1", timeout=5)
    b.driver.connect()
    st = b.driver.status()
    assert st["boot"] == 2 and not st["homed"] and not st["moving"]
    assert st["encoders"][2] == -140 + 35 == b.shaft[2]  # reset after 35 pulses


@pytest.mark.parametrize("faults", ["uart-corrupt=0.03", "uart-drop=0.03",
                                    "uart-corrupt=0.03&uart-drop=0.03"])
def test_each_command_runs_once_over_a_bad_line(make, kind, faults):
    b = make(faults)
    b.driver.home()
    for act in range(1, 17):  # every motor 10 steps and back
        if act > 8:  # the board queues 8: wait for room, as the executor does
            b.finish(act - 8)
        motor = (act - 1) // 2
        first = 10 if START[motor] == -P.HALF_RANGE else -10  # within the range
        assert b.move(act, motor, START[motor] + first if act % 2 else START[motor]) == P.OK
    b.finish(16)
    counts = b.counts()
    if kind == "python":  # the Python board counts activations per id
        assert counts["executions"] == {act: 1 for act in range(1, 17)}
    assert counts["activations"] == [2] * 8 and counts["pulses"] == [20] * 8
    assert b.driver.duplicates == 0 and sorted(b.driver.done) == list(range(1, 17))
    assert counts["shaft"] == START and b.driver.status()["encoders"] == START
    assert b.driver.link.resends + b.driver.status()["board_resends"] > 0


def test_every_motor_is_driven_homed_and_reported(board):
    """All eight motors (four sections): each moved on its own pins (the harness counts
    its STEP pulses and turns its shaft by its DIR), read by its own encoder, counted by
    the board; HOME reads every encoder."""
    assert board.move(1, 7, -10) == P.E_NOT_HOMED
    board.driver.home()
    assert board.driver.status()["positions"] == START
    steps = [35, -35, 35, -35, 35, -35, -35, 35]  # motor 7 is at -350: up
    after = [a + b for a, b in zip(START, steps)]
    for m in range(P.MOTORS):
        assert board.move(m + 1, m, after[m]) == P.OK
    report = board.finish(P.MOTORS)
    assert [report[f"enc{i}"] for i in range(P.MOTORS)] == after
    assert board.pulses == [35] * P.MOTORS and board.shaft == after
    assert board.counts()["activations"] == [1] * P.MOTORS
    st = board.driver.status()
    assert st["positions"] == st["encoders"] == after and not st["moving"]
    for m in range(P.MOTORS):  # each DONE: the motors after it had moved
        done = board.driver.done[m + 1]
        assert done["steps"] == steps[m]
        assert [done[f"enc{i}"] for i in range(P.MOTORS)] == after[:m + 1] + START[m + 1:]


def test_refuses_bad_commands(board):
    board.driver.home()
    assert board.move(1, P.MOTORS, 10) == P.E_BAD
    with pytest.raises(HardwareError, match="MOVE payload"):
        board.move(3, 0, 40000)


def test_joystick_moves_a_motor_and_reports_it(board):
    board.driver.home()
    assert board.driver.command("MANUAL_MODE", on=1) == P.OK
    assert board.driver.status()["queue_free"] == 8
    assert board.move(1, 0, 10) == P.E_BAD  # no queued moves in manual mode
    board.port.joystick(1, 1000)  # axis 1 (board motor 1) pushed up
    board.driver.wait_for(lambda: board.pulses[1] >= 30, "manual steps", timeout=10)
    board.port.joystick(1, 512)
    board.driver.wait_for(lambda: board.driver.manual, "MANUAL report", timeout=10)
    (report,) = board.driver.manual
    moved = board.shaft[1] - START[1]
    assert report["motor"] == 1 and report["steps"] == moved == board.pulses[1] >= 30
    assert report["enc1"] == START[1] + moved and board.pulses[0] == 0
    board.port.joystick(6, 0)  # axis 6 (section 4) pulled down, then the mode ends
    board.driver.wait_for(lambda: board.pulses[6] >= 10, "manual steps", timeout=10)
    assert board.driver.command("MANUAL_MODE", on=0) == P.OK
    board.driver.wait_for(lambda: len(board.driver.manual) == 2, "MANUAL report", timeout=10)
    assert board.driver.manual[1]["motor"] == 6
    assert board.driver.manual[1]["steps"] == board.shaft[6] - START[6] < 0
    assert not board.driver.wait_idle()["moving"]


def test_joystick_stops_at_the_range(board):
    board.driver.home()
    assert board.move(1, 1, 350) == P.OK  # motor 1 from +70 to +350
    board.finish(1)
    board.driver.checked("MANUAL_MODE", on=1)
    board.port.joystick(1, 1023)  # motor 1 has priority, but is at its limit
    board.port.joystick(2, 1023)
    board.driver.wait_for(lambda: board.pulses[2] >= 10, "manual steps", timeout=10)
    board.driver.checked("MANUAL_MODE", on=0)
    board.driver.wait_idle()
    assert board.pulses[1] == 280 and board.shaft[1] == 350


def test_cut_frames_never_move_a_motor(board):
    """MOVEs cut short at every byte, each followed at once by the next frame (the
    splices the old framing decoded as MOVEs never sent): the board runs none of them,
    and the whole STATUS after each is still understood."""
    board.driver.home()
    for cut in range(1, len(P.encode_frame(0, P.MSG["MOVE"].type, bytes(5))) - 1):
        seq = board.driver.link.next_seq
        move = P.encode_frame(seq, P.MSG["MOVE"].type,
                              P.MSG["MOVE"].pack(act=1, motor=0, target=70 + cut))
        board.port.write(move[:cut])
        assert board.driver.status()["queue_free"] == 8  # the STATUS went out as seq
    assert board.pulses == [0] * P.MOTORS and 1 not in board.driver.done


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def test_an_idle_firmware_board_sleeps_instead_of_spinning():
    """The firmware sleeps between interrupts when it has nothing to do, so its harness
    paces the skipped cycles instead of simulating a busy loop (which takes most of a
    core at speed 2; the figures are in docs/decisions.md)."""
    if not Path("/proc/self/stat").exists():
        pytest.skip("no /proc here to read a process's CPU time from")
    b = Board("firmware")
    try:
        b.driver.home()
        pid = b.port.process.pid
        before, t0 = _cpu_seconds(pid), time.monotonic()
        time.sleep(2.0)  # the idle time measured, not a wait for an event
        used = _cpu_seconds(pid) - before
        assert used < 0.25 * (time.monotonic() - t0), used
        assert b.driver.status()["encoders"] == START  # and it still answers
    finally:
        b.close()
