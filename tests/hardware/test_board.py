"""The board's behaviour through the protocol: a conformance suite.

Every test drives a board only through :class:`BoardDriver` (the protocol), and reads the
harness's independent counts (STEP pulses, shafts, activations started). It runs against
each board in ``BOARDS``: the Python board, and the firmware in simavr (skipped, with the
reason, where ``make firmware`` could not build it).
"""

from __future__ import annotations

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


class Board:
    """A driver on a fresh board, plus the harness's counts (not the firmware's)."""

    def __init__(self, kind: str, faults: str = "") -> None:
        if kind == "firmware" and unavailable():
            pytest.skip(f"the simavr board cannot run here: {unavailable()}")
        self.kind = kind
        self.port = open_port(URLS[kind] + faults, start=START)
        self.driver = BoardDriver(self.port).connect()

    def counts(self) -> dict:
        return self.port.harness_counts()

    @property
    def pulses(self) -> list[int]:
        return self.counts()["pulses"]

    @property
    def shaft(self) -> list[int]:
        return self.counts()["shaft"]

    def move(self, act: int, motor: int, steps: int) -> int:
        return self.driver.command("MOVE", act=act, motor=motor, steps=steps)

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


def test_range_enforced_on_the_queued_target(board):
    board.driver.home()
    assert board.move(1, 3, 1) == P.E_RANGE  # 350 + 1
    assert board.move(2, 1, 200) == P.OK  # 70 + 200 = 270
    assert board.move(3, 1, 100) == P.E_RANGE  # 270 + 100 queued beyond +350
    assert board.move(4, 1, 80) == P.OK  # exactly 350
    board.finish(4)
    assert board.shaft[1] == 350 and board.pulses[1] == 280


def test_one_motor_at_a_time_in_order(board):
    board.driver.home()
    for act, (motor, steps) in enumerate([(0, 35), (1, -35), (0, -35)], start=1):
        assert board.move(act, motor, steps) == P.OK
    board.finish(3)
    done = board.driver.done
    assert [done[a]["enc0"] for a in (1, 2, 3)] == [35, 35, 0]
    assert [done[a]["enc1"] for a in (1, 2, 3)] == [70, 35, 35]


def test_lost_steps_latch_an_alarm_cleared_only_after_homing(make):
    b = make("lost-steps=1:1:1:20")
    b.driver.home()
    assert b.move(1, 0, 70) == P.OK and b.move(2, 1, 70) == P.OK
    report = b.finish(1)
    assert report["result"] == P.DONE_ALARM and report["enc0"] == 50
    assert b.finish(2)["result"] == P.DONE_CANCELLED  # the queue is dropped
    assert b.pulses == [70] + [0] * 7
    assert b.driver.status()["alarm"] == P.ALARMS[P.A_ENCODER_DISAGREES]
    assert b.move(3, 0, 10) == P.E_ALARM
    assert b.driver.command("CLEAR") == P.E_NOT_HOMED
    b.driver.home()
    b.driver.clear()
    assert b.driver.status()["positions"][0] == 50
    assert b.move(4, 0, 10) == P.OK and b.finish(4)["result"] == P.DONE_OK


def test_encoder_check_bits(make):
    b = make("encoder-misread=1:2:1")
    b.driver.home()
    b.move(1, 1, 35)
    assert b.finish(1)["result"] == P.DONE_ALARM
    assert b.driver.status()["alarm"] == P.ALARMS[P.A_CHECK_BITS]


def test_stop_halts_now_and_drops_the_queue(board):
    board.driver.home()
    for act in (1, 2, 3):
        board.move(act, 0, 300 if act == 1 else -10)
    board.driver.wait_for(lambda: board.pulses[0] >= 20, "motion", timeout=10)
    board.driver.stop()
    first = board.finish(1)
    assert first["result"] == P.DONE_STOPPED and 20 <= first["steps"] < 300
    assert board.finish(3)["result"] == P.DONE_CANCELLED
    assert board.shaft[0] == first["steps"] == board.pulses[0]
    assert board.move(4, 0, 5) == P.E_STOPPED
    board.driver.clear()
    assert board.move(5, 0, 5) == P.OK


def test_reset_is_seen_and_the_session_reopened(make):
    b = make("reset=1")
    b.driver.home()
    b.move(1, 2, 140)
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
        assert b.move(act, motor, first if act % 2 else -first) == P.OK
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
    for m in range(P.MOTORS):
        assert board.move(m + 1, m, steps[m]) == P.OK
    report = board.finish(P.MOTORS)
    after = [a + b for a, b in zip(START, steps)]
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
    assert board.move(2, 0, 0) == P.E_BAD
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
    assert board.move(1, 1, 280) == P.OK  # motor 1 to +350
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
                              P.MSG["MOVE"].pack(act=1, motor=0, steps=70 + cut))
        board.port.write(move[:cut])
        assert board.driver.status()["queue_free"] == 8  # the STATUS went out as seq
    assert board.pulses == [0] * P.MOTORS and 1 not in board.driver.done
