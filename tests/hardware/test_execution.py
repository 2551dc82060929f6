"""Execution with the intent log, and ``crplan robot demo``'s contract (issue 16)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from crplan.cli.main import main
from crplan.errors import MotorRangeError
from crplan.hardware.driver import BoardDriver
from crplan.hardware.errors import HardwareError
from crplan.hardware.execution import (
    Edge,
    Executor,
    Progress,
    grid_positions,
    measure,
    plan_edges,
    positions_along,
)
from crplan.hardware.ports import open_port
from crplan.hardware.simavr_board import unavailable
from crplan.robot import Robot
from crplan.wear import intent_log
from crplan.wear.store import Move, WearStore

DEMO = ["robot", "demo", "--board", "python", "--robot", "R", "--env", "1", "--sections", "2",
        "--start", "50,47", "--goal", "3,14", "--preset", "7", "--planner", "astar", "--json"]
#: The plan the demo makes (astar, preset 7), section by section, and where its
#: activations leave the motors (steps). Planned on the motor states, it no longer
#: arrives at the equator point 1 along one family and leaves along the other (which
#: left section 1's motors at (70, 350), 143 mm from point 3): point 3 is motor 1 first
#: (-3, 4) activations, (-210, 280) steps.
PATHS = [[50, 72, 79, 80, 81, 82, 57, 36, 19, 6, 5, 4, 3], [47, 29, 25, 14]]
GOAL_STEPS = [[-210, 280], [-140, 350]]
PLANNED = [[420, 420], [0, 210]]


@pytest.fixture(params=["python", "firmware"])
def board(request):
    """The board a demo runs on (the firmware's skipped, with the reason, where it could
    not be built)."""
    if request.param == "firmware" and unavailable():
        pytest.skip(f"the simavr board cannot run here: {unavailable()}")
    return request.param


def demo(tmp_path, capsys, *extra: str, db: str = "f.db", board: str = "python"
         ) -> tuple[int, dict]:
    args = [*DEMO, "--db", str(tmp_path / db), *extra]
    if board == "firmware":
        args = [a if a != "python" else "firmware" for a in args]
        args += ["--port", "simavr://?seed=1&speed=2"]
    code = main(args)
    out = capsys.readouterr().out
    return code, json.loads(out) if out.strip() else {}


# ------------------------------------------------------------------ measuring
EDGES = [Edge(0, 0, 1, 70), Edge(0, 1, 1, 70), Edge(0, 2, 2, -70), Edge(1, 0, 1, 70)]


@pytest.mark.parametrize("encoders, expected", [
    ([0, 0, 0, 0], Progress(0)),
    ([30, 0, 0, 0], Progress(0, 30)),
    ([70, 0, 0, 0], Progress(1)),
    ([140, -69, 0, 0], Progress(2, -69)),
    ([140, -70, 70, 0], Progress(4)),
])
def test_measure_by_hand(encoders, expected):
    assert measure([0, 0, 0, 0], EDGES, encoders) == expected


def test_measure_refuses_positions_off_the_path():
    with pytest.raises(HardwareError, match="not on the path"):
        measure([0, 0, 0, 0], EDGES, [70, 10, 0, 0])  # motor 2 turned before motor 1 ended
    with pytest.raises(HardwareError, match="not on the path"):
        measure([0, 0, 0, 0], EDGES, [-10, 0, 0, 0])  # the wrong way


def test_progress_steps_per_section_and_motor():
    assert Progress(2, -30).steps(EDGES, 2).tolist() == [[140, 30], [0, 0]]
    assert Progress(4).steps(EDGES, 2).tolist() == [[140, 70], [70, 0]]


def test_plan_edges_follow_the_motor_tables(env1):
    graph = Robot.section_graph(env1)
    edges = plan_edges([graph, graph], PATHS)
    assert len(edges) == 15 and all(abs(e.steps) == 70 for e in edges)
    along = positions_along(grid_positions([graph, graph], [50, 47])[0], edges)
    assert along[-1] == GOAL_STEPS[0] + GOAL_STEPS[1]
    # every state before an edge is a motor position of its point in the paper's tables
    tables = env1.motor_position_tables()
    for e, before in zip(edges, along):
        index = PATHS[e.section][e.index]
        assert any(t[index].tolist() == before[2 * e.section:2 * e.section + 2]
                   for t in tables)


# ------------------------------------------------------------------ the demo
def test_demo_without_faults(tmp_path, capsys, board):
    code, d = demo(tmp_path, capsys, board=board)
    assert code == 0 and d["board"] == board
    assert d["planned_steps"] == d["pulses"] == d["recorded_steps"] == PLANNED
    assert d["encoders"] == GOAL_STEPS and d["paths"] == PATHS
    assert d["alarms"] == [] and d["duplicates"] == 0
    if board == "python":  # simulated time: nothing is late, nothing resent
        assert d["resends"] == 0
    assert d["moves_planned"] == d["moves_executed"] == 5 and d["moves_aborted"] == 0
    with WearStore.open(tmp_path / "f.db") as store:
        assert store.robot("R").pose == (3, 14)
        assert intent_log.positions(store, "R") == [-210, 280, -140, 350]
        assert [i["state"] for i in intent_log.intents(store, "R")] == ["done"]
        (move,) = store.moves("R")
        assert move["params"]["intent"] == 1 and move["paths"] == PATHS


@pytest.mark.parametrize("faults", [["uart-corrupt=0.02"], ["uart-drop=0.02"],
                                    ["uart-corrupt=0.02", "uart-drop=0.02"]])
def test_demo_over_a_bad_line(tmp_path, capsys, faults, board):
    code, d = demo(tmp_path, capsys, *[x for f in faults for x in ("--fault", f)],
                   board=board)
    assert code == 0
    assert d["planned_steps"] == d["pulses"] == d["recorded_steps"] == PLANNED
    assert d["encoders"] == GOAL_STEPS and d["alarms"] == []
    assert d["duplicates"] == 0 and d["resends"] > 0


#: The demo's activations (board motor, steps): S1M2 -140, S1M1 +210, S1M2 +280,
#: S1M1 -210, S2M2 +210, from (-210, 140, -140, 140).


def test_demo_lost_steps_alarm_and_abort(tmp_path, capsys, board):
    code, d = demo(tmp_path, capsys, "--fault", "lost-steps=1:2:2:20", board=board)
    assert code == 1 and d["moves_aborted"] == 1 and d["moves_executed"] == 2  # an alarm
    (alarm,) = d["alarms"]
    assert (alarm["section"], alarm["motor"], alarm["activation"]) == (1, 2, 3)
    # activation 3 is section 1's motor 2, +280 steps from 0: 20 of them lost
    assert d["pulses"] == [[210, 140 + 280], [0, 0]]
    assert d["encoders"] == [[0, 260], [-140, 140]]
    assert d["recorded_steps"] == [[210, 140 + 260], [0, 0]] != d["planned_steps"]
    with WearStore.open(tmp_path / "f.db") as store:
        (intent,) = intent_log.intents(store, "R")
        assert intent["state"] == "aborted"
        assert intent_log.positions(store, "R") == [0, 260, -140, 140]
        assert store.moves("R")[0]["params"]["aborted"] is True


def test_no_move_after_an_alarm_until_cleared(tmp_path, capsys):
    db = str(tmp_path / "f.db")
    port = f"sim://?state={tmp_path / 'board.pkl'}"
    code, d = demo(tmp_path, capsys, "--port", port, "--fault", "lost-steps=1:2:2:20")
    assert d["alarms"]
    args = ["--port", port, "--db", db, "--robot", "R", "--json"]
    assert main(["robot", "execute", *args, "--goal", "3,14", "--preset", "7"]) == 1
    assert "alarm" in capsys.readouterr().err
    assert main(["robot", "clear", *args]) == 0
    status = json.loads(capsys.readouterr().out)
    assert status["board"]["alarm"] is None and status["encoders"] == [[0, 260], [-140, 140]]
    with WearStore.open(db) as store:
        before = store.motor_steps("R")
    assert main(["robot", "execute", *args, "--goal", "3,14", "--preset", "7"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert not out["aborted"]
    with WearStore.open(db) as store:
        gained = store.motor_steps("R") - before
        # first the 50 steps back to the grid point (a jog), then the plan
        assert gained.tolist() == (np.array(out["steps"]) + [[0, 50], [0, 0]]).tolist()
        assert [m["planner"] for m in store.moves("R")] == ["astar", "jog", "astar"]
        assert intent_log.positions(store, "R") == out["encoders"]


def test_demo_board_reset_mid_move(tmp_path, capsys, board):
    code, d = demo(tmp_path, capsys, "--fault", "reset=3", board=board)
    assert code == 1 and d["moves_aborted"] == 1 and d["alarms"] == []
    # the reset came after 35 pulses of activation 3 (motor 2 of section 1, +280 steps)
    assert d["pulses"] == [[210, 140 + 35], [0, 0]]
    assert d["recorded_steps"] == d["pulses"]
    assert d["encoders"] == [[0, 35], [-140, 140]]
    with WearStore.open(tmp_path / "f.db") as store:
        assert intent_log.positions(store, "R") == [0, 35, -140, 140]
        assert store.motor_steps("R").tolist() == d["recorded_steps"]


def test_demo_encoder_check_bits(tmp_path, capsys, board):
    code, d = demo(tmp_path, capsys, "--fault", "encoder-misread=1:1:1", board=board)
    assert code == 1 and d["moves_aborted"] == 1
    (alarm,) = d["alarms"]
    assert alarm["alarm"] == "encoder check bits failed" and alarm["activation"] == 2
    assert d["recorded_steps"] == d["pulses"] == [[210, 140], [0, 0]]


@pytest.fixture
def kill_port(board, tmp_path):
    """A port whose board outlives the host (a state file, or a detached harness)."""
    if board == "python":
        yield "python", f"sim://?state={tmp_path / 'board.pkl'}"
        return
    url = f"simavr://?state={tmp_path / 'harness'}&seed=1"
    yield "firmware", url
    from crplan.hardware.simavr_board import SimavrPort

    if (tmp_path / "harness.pty").exists():
        port = SimavrPort(url)
        port.shutdown()
        port.close()


def test_host_killed_mid_move_then_reconciled(tmp_path, kill_port):
    """A real SIGKILL of the host process in activation 3 (from the simulated board);
    the board goes on with what it was sent; the next connection records it, once."""
    kind, port = kill_port
    db = str(tmp_path / "f.db")
    cli = [sys.executable, "-m", "crplan.cli.main"]
    demo_args = [a if a != "python" else kind for a in DEMO]
    killed = subprocess.run([*cli, *demo_args, "--db", db, "--port", port, "--fault",
                             "host-kill=3"], capture_output=True, text=True, timeout=120)
    assert killed.returncode == -9, killed.stderr
    with WearStore.open(db) as store:
        assert [i["state"] for i in intent_log.intents(store, "R")] == ["open"]
        assert store.motor_steps("R").sum() == 0
    status = [*cli, "robot", "status", "--port", port, "--db", db, "--robot", "R", "--json"]
    first = json.loads(subprocess.run(status, capture_output=True, text=True, check=True,
                                      timeout=120).stdout)
    assert first["reconciled"] == [1]
    assert first["encoders"] == GOAL_STEPS  # all five activations had been sent
    assert first["motor_steps"] == PLANNED and first["pose"] == [3, 14]
    again = json.loads(subprocess.run(status, capture_output=True, text=True, check=True,
                                      timeout=120).stdout)
    assert again["reconciled"] == [] and again["motor_steps"] == PLANNED


# ------------------------------------------------------------------ crashes in the host
@pytest.fixture
def robot(tmp_path, env1):
    db = tmp_path / "f.db"
    with WearStore.create(db) as store:
        store.add_robot("R", env1, 2, pose=[50, 47])
    store = WearStore.open(db)
    port = open_port("sim://?seed=5", start=grid_positions([env1, env1], [50, 47])[0])
    driver = BoardDriver(port).connect()
    driver.home()
    yield store, driver, Executor(driver, store, "R", Robot(store, "R").environment.sections)
    store.close()


def test_crash_between_the_move_and_closing_its_intent(robot, monkeypatch):
    store, driver, executor = robot

    def crash(*args, **kwargs):
        raise KeyboardInterrupt("host dies here")

    monkeypatch.setattr(intent_log, "close_intent", crash)
    with pytest.raises(KeyboardInterrupt):
        executor.execute(PATHS, {"planner": "astar"})
    monkeypatch.undo()
    assert store.motor_steps("R").tolist() == PLANNED  # the move is in the store
    assert [i["id"] for i in intent_log.open_intents(store, "R")] == [1]
    assert executor.reconcile() == [1]
    assert executor.reconcile() == []
    assert store.motor_steps("R").tolist() == PLANNED and store.move_count("R") == 1
    assert intent_log.positions(store, "R") == GOAL_STEPS[0] + GOAL_STEPS[1]


def test_nothing_sent_beyond_the_range(robot):
    store, driver, executor = robot
    with pytest.raises(MotorRangeError, match="nothing sent"):
        executor.jog(0, -141)  # section 1's motor 1 is at -210
    assert driver.port.machine.pulses == [0] * 8
    assert intent_log.intents(store, "R") == []


def test_moves_carry_the_planned_targets_and_the_board_makes_up_lost_steps(tmp_path, env1):
    """Protocol 4: each MOVE carries its activation's planned absolute target, computed
    from no measurement; two steps lost by motor 0's first activation (the tolerance) are
    made up by the board on that motor's next one, which ends exactly at its target, and
    the board's count stays on its encoder, so no HOME is needed before the jog after."""
    with WearStore.create(tmp_path / "f.db") as store:
        store.add_robot("R", env1, 2, pose=[50, 47])
    store = WearStore.open(tmp_path / "f.db")
    start = grid_positions([env1, env1], [50, 47])[0]  # [-210, 140, -140, 140]
    port = open_port("sim://?seed=5&lost-steps=1:1:1:2", start=start)
    driver = BoardDriver(port).connect()
    driver.home()
    sent: list[tuple[str, dict]] = []
    send = driver.send

    def spy(name, **values):
        sent.append((name, values))
        return send(name, **values)

    driver.send = spy  # type: ignore[method-assign]
    executor = Executor(driver, store, "R", Robot(store, "R").environment.sections)
    out = executor.execute(PATHS, {"planner": "astar"})
    moves = [v for name, v in sent if name == "MOVE"]
    # activations: motor 1 -140, motor 0 +210, motor 1 +280, motor 0 -210, motor 3 +210
    assert [(v["motor"], v["target"]) for v in moves] == [
        (1, 0), (0, 0), (1, 280), (0, -210), (3, 350)]
    assert not out.aborted and out.encoders == GOAL_STEPS[0] + GOAL_STEPS[1]
    assert driver.done[2]["enc0"] == -2  # two lost on the way up ...
    assert driver.done[4]["steps"] == -208  # ... and not driven again on the way down
    assert port.machine.pulses[0] == 210 + 208 and port.machine.shaft[0] == -210
    jog = executor.jog(1, -30)
    assert not jog.aborted and jog.encoders[1] == 250
    assert [v for name, v in sent if name == "MOVE"][-1] == {"act": 1, "motor": 1,
                                                             "target": 250}
    assert "HOME" not in [name for name, _ in sent]  # the board's count was its encoder's
    driver.close()
    store.close()


def test_jog_is_recorded_with_its_steps(robot):
    store, driver, executor = robot
    out = executor.jog(1, -30)
    assert not out.aborted and out.encoders == [-210, 110, -140, 140]
    assert store.motor_steps("R").tolist() == [[0, 30], [0, 0]]
    assert store.robot("R").pose == (50, 47)  # off the grid: the pose stays
    assert intent_log.positions(store, "R") == out.encoders
    # the next plan first goes back to the grid point (30 steps more), then moves
    result = executor.execute(PATHS, {"planner": "astar"})
    assert not result.aborted
    assert store.motor_steps("R").tolist() == [[420, 420 + 60], [0, 210]]
    # the moves' motor steps add up to the totals, the jogs' included
    assert (sum(np.array(m["motor_steps"]) for m in store.moves("R"))
            == store.motor_steps("R")).all()
    assert [m["planner"] for m in store.moves("R")] == ["jog", "jog", "astar"]


def test_refuses_a_robot_that_moved_unrecorded(robot):
    store, driver, executor = robot
    intent_log.set_positions(store, "R", [0, 0, 0, 0])
    with pytest.raises(HardwareError, match="differ from the recorded motor positions"):
        executor.execute(PATHS, {"planner": "astar"})


def test_joystick_moves_are_recorded_with_their_steps(robot):
    store, driver, executor = robot
    driver.checked("MANUAL_MODE", on=1)
    driver.port.joystick(0, 900)
    driver.wait_for(lambda: driver.port.machine.pulses[0] >= 40, "manual steps")
    driver.port.joystick(0, 512)
    driver.wait_for(lambda: driver.manual, "MANUAL report")
    driver.port.joystick(3, 100)
    driver.wait_for(lambda: driver.port.machine.pulses[3] >= 20, "manual steps")
    driver.checked("MANUAL_MODE", on=0)
    driver.wait_idle()
    moved = [driver.port.machine.pulses[0], -driver.port.machine.pulses[3]]
    assert executor.record_manual() == 2
    assert store.motor_steps("R").tolist() == [[moved[0], 0], [0, -moved[1]]]
    assert intent_log.positions(store, "R") == [-210 + moved[0], 140, -140, 140 + moved[1]]
    assert [m["planner"] for m in store.moves("R")] == ["manual", "manual"]
    # the next plan first drives both motors back to the grid point, then moves
    out = executor.execute(PATHS, {"planner": "astar"})
    assert not out.aborted and out.encoders == GOAL_STEPS[0] + GOAL_STEPS[1]


def test_refuses_a_pose_moved_by_a_dry_run(robot, env1):
    store, driver, executor = robot
    executor.execute(PATHS, {"planner": "astar"})
    store.execute("R", [env1, env1], Move(paths=[[3, 2], [14]]))  # recorded, not driven
    with pytest.raises(HardwareError, match="differ from the recorded motor positions"):
        executor.execute([[2, 3], [14]], {"planner": "astar"})


def test_plan_execute_with_a_port_drives_and_records_what_the_encoders_saw(tmp_path, capsys):
    db = str(tmp_path / "f.db")
    assert main(["wear", "init", "--db", db, "--robot", "R", "--env", "1", "--sections", "2"]) == 0
    capsys.readouterr()
    port = f"sim://?state={tmp_path / 'board.pkl'}"
    base = ["plan", "--db", db, "--robot", "R", "--goal", "3,14", "--preset", "7", "--json"]
    # a port without --execute is refused before anything happens
    assert main([*base, "--port", port]) == 2
    assert "needs --execute" in capsys.readouterr().err
    assert main(["robot", "home", "--port", port, "--db", db, "--robot", "R"]) == 0
    capsys.readouterr()
    assert main([*base, "--execute", "--port", port]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["reached"] and not out["execution"]["aborted"]
    with WearStore.open(db) as store:
        (move,) = store.moves("R")
        (intent,) = intent_log.intents(store, "R")
        assert intent["state"] != "aborted"
        assert store.motor_steps("R").tolist() == move["motor_steps"]
        assert store.robot("R").pose == (3, 14)


# ------------------------------------------------------------------ four sections
#: The demo on the paper's 4-section robot: sections 1 and 2 as above, sections 3 and 4
#: from straight up (point 82) to points 57 and 36 of Environment 1.
DEMO4 = ["--sections", "4", "--start", "50,47,82,82", "--goal", "3,14,57,36"]
PATHS4 = [*PATHS, [82, 57], [82, 57, 36]]
PLANNED4 = [*PLANNED, [0, 70], [0, 140]]
GOAL_STEPS4 = [*GOAL_STEPS, [0, 70], [0, 140]]


def _with(args: list[str], options: list[str]) -> list[str]:
    """``args`` with each of ``options``' flags given its new value."""
    out = list(args)
    for flag, value in zip(options[::2], options[1::2]):
        out[out.index(flag) + 1] = value
    return out


def test_demo_on_four_sections(tmp_path, capsys, board, monkeypatch):
    """Eight motors: the plan's steps are the pulses the harness counted on each motor's
    pins and the steps recorded, sections 3 and 4 on board motors 4..7."""
    monkeypatch.setattr(sys.modules[__name__], "DEMO", _with(DEMO, DEMO4))
    code, d = demo(tmp_path, capsys, board=board)
    assert code == 0 and d["paths"] == PATHS4
    assert d["planned_steps"] == d["pulses"] == d["recorded_steps"] == PLANNED4
    assert d["encoders"] == GOAL_STEPS4 and d["alarms"] == [] and d["duplicates"] == 0
    with WearStore.open(tmp_path / "f.db") as store:
        assert store.robot("R").pose == (3, 14, 57, 36)
        assert intent_log.positions(store, "R") == [x for p in GOAL_STEPS4 for x in p]


def test_demo_on_four_sections_alarm_in_section_4(tmp_path, capsys, board, monkeypatch):
    """Section 4's motor 2 (board motor 7) loses 20 steps in its first activation (the
    plan's last): the alarm names it, the store records the 120 steps its shaft turned."""
    monkeypatch.setattr(sys.modules[__name__], "DEMO", _with(DEMO, DEMO4))
    code, d = demo(tmp_path, capsys, "--fault", "lost-steps=4:2:1:20", board=board)
    assert code == 1 and d["moves_executed"] == 6 and d["moves_aborted"] == 1
    (alarm,) = d["alarms"]
    assert (alarm["section"], alarm["motor"], alarm["activation"]) == (4, 2, 7)
    assert d["pulses"] == PLANNED4 and d["encoders"][3] == [0, 120]
    assert d["recorded_steps"] == [*PLANNED, [0, 70], [0, 120]]


#: One sequence of goals for the 4-section robot (Environment 1), with its planners (A*
#: reaches every goal; not the exact planner: its first 4-section plan takes 10 s).
SEQUENCE4 = [((3, 14, 57, 36), "astar"), ((50, 47, 3, 14), "astar"),
             ((82, 82, 82, 82), "astar")]


def _four_section_sequence(board: str, tmp_path, faults: str) -> list[dict]:
    """The sequence on a fresh 4-section robot and board; after each execution the
    harness's pulses and shafts, the encoders, the store's totals, pose and moves."""
    from crplan.app.session import EnvironmentSpec, PlanQuery, Session
    from crplan.decision.ahp import preset_weights

    db = tmp_path / f"{board}.db"
    url = ("sim://?seed=2" if board == "python" else "simavr://?seed=2&speed=0") + faults
    seen = []
    with WearStore.create(db) as store:
        store.add_robot("R", EnvironmentSpec(1, sections=4).build().sections[0], 4)
        driver = BoardDriver(open_port(url)).connect()
        try:
            driver.home()
            executor = Executor(driver, store, "R", Robot(store, "R").environment.sections)
            for goal, planner in SEQUENCE4:
                with Session.of_robot(db, "R", readonly=True) as session:
                    result = session.plan(PlanQuery(planner=planner, goal=goal, seed=1,
                                                    weights=preset_weights(7).tolist()))
                outcome = executor.execute(result.section_paths(), result.recorded_plan())
                encoders = executor.mine(driver.wait_idle()["encoders"])
                assert executor.mismatch(encoders) is None  # the invariant
                counts = driver.port.harness_counts()
                seen.append({"aborted": outcome.aborted, "pose": list(store.robot("R").pose),
                             "encoders": encoders, "pulses": counts["pulses"],
                             "shaft": counts["shaft"],
                             "recorded": store.motor_steps("R").tolist(),
                             "moves": [m["motor_steps"] for m in store.moves("R")]})
        finally:
            driver.close()
    return seen


@pytest.mark.parametrize("faults", ["", "&lost-steps=3:1:1:2"])
def test_a_four_section_sequence_is_the_same_on_both_boards(tmp_path, faults):
    """The two boards in lockstep on one 4-section sequence: the same pulses on each of
    the 8 motors, encoders, recorded steps and moves after every execution (with 2 steps
    lost, within the tolerance, on section 3's motor 1 and made up by the next
    activation). Without faults the store's totals are the pulses the harness counted."""
    if unavailable():
        pytest.skip(f"the simavr board cannot run here: {unavailable()}")
    python = _four_section_sequence("python", tmp_path, faults)
    assert [s["pose"] for s in python] == [list(g) for g, _ in SEQUENCE4]
    assert not any(s["aborted"] for s in python)
    assert all(s["encoders"] == s["shaft"] for s in python)
    assert all(sum(s["pulses"][4:]) > 0 for s in python)  # sections 3 and 4 were driven
    # the 2 steps lost on board motor 4 were made up: 2 pulses beyond its 70-step grid
    assert python[-1]["pulses"][4] % 70 == (2 if faults else 0)
    if not faults:
        assert all(np.ravel(s["recorded"]).tolist() == s["pulses"] for s in python)
    assert _four_section_sequence("firmware", tmp_path, faults) == python


def test_a_robot_of_fewer_sections_never_drives_the_other_motors(tmp_path, board):
    """A 3-section robot on the 8-motor board: motors 0..5 are its, 6 and 7 stay at 0,
    homed, and get no pulse."""
    from crplan.app.session import EnvironmentSpec

    with WearStore.create(tmp_path / "f.db") as store:
        store.add_robot("R", EnvironmentSpec(1, sections=3).build().sections[0], 3)
        url = "sim://?seed=4" if board == "python" else "simavr://?seed=4&speed=0"
        driver = BoardDriver(open_port(url, start=[0] * 6)).connect()
        try:
            driver.home()
            executor = Executor(driver, store, "R", Robot(store, "R").environment.sections)
            out = executor.execute([[82, 57, 36], [82, 57], [82, 57, 36, 19]],
                                   {"planner": "test"})
            assert not out.aborted and len(out.encoders) == 6
            pulses = driver.port.harness_counts()["pulses"]
            assert pulses[6:] == [0, 0] and sum(pulses[:6]) == 6 * 70
            assert driver.status()["encoders"][6:] == [0, 0]
            assert store.motor_steps("R").shape == (3, 2)
        finally:
            driver.close()


def test_the_board_drives_four_sections_and_refuses_five():
    from crplan.errors import ParameterError

    Executor.check_sections("R", 4)
    with pytest.raises(ParameterError, match=r"5 sections: the board drives 8 motors \(4 "
                                             r"sections\)"):
        Executor.check_sections("R", 5)
