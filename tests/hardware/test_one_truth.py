"""One robot, one truth: generated sequences of robot commands on a simulated board,
checked after every command against an oracle written apart from crplan's code.

The oracle sees only the simulated machine's shafts: every shaft step, in the order the
motors turned (the Python board's ``Machine.pulse``), replayed through the paper's
formulas (SPEC §2 for Environments 1 and 2, SPEC §10 for the arc model). Environment 1
puts the tip by the motor positions *and* the order the motors moved, so the oracle
follows the two-stage rule itself: a motor may only turn where the model defines the
tip (motor 1 on motor 1's main arc or on a motor-2-first additional arc, motor 2 alike);
anything else is a move the robot cannot make and fails the test.

After every command: the encoders equal the store's recorded motor positions; on a
grid point, every section's tip from the oracle is the recorded pose's point (exactly,
to rounding); the moves of the store's export add up to its motor totals and segment
counts; no goal within the motors' range is refused.
"""

from __future__ import annotations

import contextlib
import io
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from hypothesis.stateful import (
    RuleBasedStateMachine,
    initialize,
    invariant,
    precondition,
    rule,
    run_state_machine_as_test,
)

from crplan.app.session import PlanQuery, Session
from crplan.cli.main import main
from crplan.decision.ahp import preset_weights
from crplan.hardware.driver import BoardDriver
from crplan.hardware.errors import HardwareError, LinkStalled, PortBusy
from crplan.hardware.execution import Executor
from crplan.hardware.ports import open_port
from crplan.wear.store import WearStore
from tests.conftest import tally

R_MM = 140.0  # SPEC §1: the section's length (rigid rod and arc alike)
HALF_CIRCLE_STEPS = 700  # SPEC §1: M, steps to pass a half circle
TOLERANCE_STEPS = 2  # the firmware's TOLERANCE (firmware/main.c), read independently
GRID_STEPS = 70  # SPEC §1: steps per activation, the default the sequences use


# ----------------------------------------------------------------- the oracle
def angle(steps: int) -> float:
    return math.pi * steps / HALF_CIRCLE_STEPS


def two_stage_tip(s1: int, s2: int, family: int | None) -> np.ndarray:
    """SPEC §2: motor 1 first (R sin a, -R cos a sin b, R cos a cos b), motor 2 first
    (R cos b sin a, -R sin b, R cos b cos a); on a main arc both agree."""
    a, b = angle(s1), angle(s2)
    if family == 2:
        return R_MM * np.array([math.cos(b) * math.sin(a), -math.sin(b),
                                math.cos(b) * math.cos(a)])
    return R_MM * np.array([math.sin(a), -math.cos(a) * math.sin(b),
                            math.cos(a) * math.cos(b)])


def diamond_tip(s1: int, s2: int) -> np.ndarray:
    """SPEC §2, Environment 2: x = R sin a, y = R sin b (motor 2 positive toward +y),
    z = sqrt(R^2 - x^2 - y^2)."""
    x, y = R_MM * math.sin(angle(s1)), R_MM * math.sin(angle(s2))
    return np.array([x, y, math.sqrt(max(0.0, R_MM ** 2 - x * x - y * y))])


def arc_tip(s1: int, s2: int) -> np.ndarray:
    """SPEC §10: theta_x = s1 (pi/2)/350, theta_y = s2 (pi/2)/350 (toward -y), tip
    (L/theta)((1 - cos theta) cos phi, -(1 - cos theta) sin phi, sin theta)."""
    tx, ty = s1 * (math.pi / 2) / 350, s2 * (math.pi / 2) / 350
    theta, phi = math.hypot(tx, ty), math.atan2(ty, tx)
    if theta == 0:
        return np.array([0.0, 0.0, R_MM])
    r = R_MM / theta
    return np.array([r * (1 - math.cos(theta)) * math.cos(phi),
                     -r * (1 - math.cos(theta)) * math.sin(phi), r * math.sin(theta)])


class Section:
    """One section's motors as the shafts turned them, and the two-stage family."""

    def __init__(self, s1: int, s2: int, family: int | None) -> None:
        self.s = [s1, s2]
        self.family = family

    def defined(self, motor: int) -> bool:
        """Whether the two-stage model defines a turn of ``motor`` here: motor 1 on its
        main arc (motor 2 at 0) or on a motor-2-first additional arc, motor 2 alike. At 0
        means within the tolerance: steps lost within it are the encoders' noise."""
        other = self.s[1 - motor]
        return abs(other) <= TOLERANCE_STEPS or abs(self.s[motor]) <= TOLERANCE_STEPS \
            or self.family == 2 - motor

    def turn(self, motor: int, direction: int, env_kind: int | str) -> None:
        near = [abs(x) <= TOLERANCE_STEPS for x in self.s]
        here = self.s[motor]
        grid = round(here / GRID_STEPS) * GRID_STEPS
        if abs(here - grid) <= TOLERANCE_STEPS and abs(here + direction - grid) < abs(
                here - grid):
            self.s[motor] += direction  # back toward a grid position after lost steps
            return
        if env_kind == 1:  # the two-stage rule (SPEC §2): only moves the model defines
            # leaving a main arc: the motor that moved first names the family
            if not near[1 - motor] and near[motor]:
                self.family = 2 if motor == 0 else 1
            assert near[1 - motor] or self.family == 2 - motor, (
                f"motor {motor + 1} turned at {self.s} steps, motor {self.family} first"
                if self.family else f"motor {motor + 1} turned at {self.s} steps"
            ) + ": the paper's model has no such move"
        self.s[motor] += direction
        if any(abs(x) <= TOLERANCE_STEPS for x in self.s):
            self.family = None  # on a main arc both families agree

    def tip(self, env_kind: int | str) -> np.ndarray:
        if env_kind == 1:
            return two_stage_tip(*self.s, self.family)
        if env_kind == 2:
            return diamond_tip(*self.s)
        return arc_tip(*self.s)


class HostKilled(BaseException):
    """The host process dies here (as SIGKILL would: nothing of the host runs on)."""


class Oracle:
    """Every shaft step of the machine, in order, per section."""

    def __init__(self, machine, sections: int, env_kind: int | str) -> None:
        self.env_kind = env_kind
        self.kill_after: int | None = None  # shaft steps until the host dies
        self.turned = [0] * (2 * sections)  # steps each shaft turned, either way
        self.sections = [Section(machine.shaft[2 * k], machine.shaft[2 * k + 1], None)
                         for k in range(sections)]
        for sec in self.sections:
            assert sec.s == [0, 0], "sequences start straight up"
        self.attach(machine)

    def attach(self, machine) -> None:
        """Follow ``machine``'s shafts (the board as a new host's port loaded it)."""
        assert machine.shaft[:2 * len(self.sections)] == self.positions()
        real = machine.pulse

        def pulse(motor: int, direction: int, turns: bool) -> None:
            real(motor, direction, turns)
            if turns and motor < 2 * len(self.sections):
                self.sections[motor // 2].turn(motor % 2, direction, self.env_kind)
                self.turned[motor] += 1
            if self.kill_after is not None:
                self.kill_after -= 1
                if self.kill_after <= 0:
                    self.kill_after = None
                    raise HostKilled

        machine.pulse = pulse

    def positions(self) -> list[int]:
        return [x for sec in self.sections for x in sec.s]


# ----------------------------------------------------------------- the machine
ENVIRONMENTS = (1, 2, "cc")
#: Before a command: none (twice as likely), or one of these.
FAULTS = (None, None, "lost-within", "lost-beyond", "noise", "reset", "host-kill", "freeze")


class RobotCommands(RuleBasedStateMachine):
    """Commands a lab user gives, with faults between them."""

    def __init__(self) -> None:
        super().__init__()
        self.store: WearStore | None = None

    @initialize(env=st.sampled_from(ENVIRONMENTS), sections=st.sampled_from([1, 2, 3, 4]),
                seed=st.integers(0, 2**16), state_file=st.booleans())
    def boot(self, env, sections, seed, state_file):
        import tempfile
        from pathlib import Path

        self.dir = tempfile.TemporaryDirectory()
        self.db = Path(self.dir.name) / "f.db"
        self.env_kind, self.n = env, sections
        self.store = WearStore.create(self.db)
        from crplan.app.session import EnvironmentSpec

        genv = EnvironmentSpec(env, sections=sections).build()
        self.store.add_robot("R", genv.sections[0], sections)
        # a board with a state file is locked by its host: a second host is refused
        self.url = f"sim://?seed={seed}" + (
            f"&state={Path(self.dir.name) / 'board.json'}" if state_file else "")
        self.port = open_port(self.url, start=[0, 0, 0, 0])
        self.oracle = Oracle(self.port.machine, sections, env)
        self.driver = BoardDriver(self.port).connect()
        self.driver.home()
        from crplan.robot import Robot

        self.robot = Robot(self.store, "R")
        self.graphs = self.robot.environment.sections
        self.executor = Executor(self.driver, self.store, "R", self.graphs)
        paper = genv.sections[0]
        multi = np.flatnonzero(paper.point_class == 0) if env == 1 else np.arange(3)
        near = {int(v) for u in multi for v in paper.neighbours(int(u))} | set(multi.tolist())
        self.crossings = [sorted(near)] * sections
        self.alarm = False
        self.lost_within: tuple[int, int] | None = None  # lost steps armed: (motor, K)
        self.needs_home = False
        self.commands = 0
        self.host_killed = 0
        self.frozen = 0
        self.second_hosts = 0

    def teardown(self) -> None:
        for what, n in (("commands", self.commands), ("hosts killed", self.host_killed),
                        ("boards frozen", self.frozen), ("second hosts refused",
                                                         self.second_hosts)):
            tally("generated robot sequences", what, n)
        if self.store is not None:
            tally("generated robot sequences", f"robots of {self.n} sections", 1)
        if self.store is not None:
            self.driver.close()
            self.store.close()
            self.dir.cleanup()

    # ------------------------------------------------------------- faults
    def _fault(self, **changes) -> None:
        from dataclasses import replace

        self.port.machine.faults = replace(self.port.machine.faults, **changes)

    def arm(self, data, fault: str | None) -> None:
        """A fault for the command that follows (lost steps on a motor's next
        activation, a noisy line, a reset during a later activation)."""
        machine = self.port.machine
        self._fault(uart_corrupt=0.0, uart_drop=0.0)
        if fault in ("lost-within", "lost-beyond"):
            m = data.draw(st.integers(0, 2 * self.n - 1), label="motor")
            lost = data.draw(st.integers(1, TOLERANCE_STEPS) if fault == "lost-within"
                             else st.integers(TOLERANCE_STEPS + 1, 30), label="lost")
            k = machine.activations[m] - machine.fault_base[m] + 1  # K counts from the
            self._fault(lost_steps=((m, k, lost),))  # port's opening, as --fault does
            self.lost_within = (m, machine.activations[m] + 1)  # at most its steps
        elif fault == "noise":
            self._fault(uart_corrupt=data.draw(st.sampled_from([0.01, 0.02]), label="p"),
                        uart_drop=data.draw(st.sampled_from([0.0, 0.01]), label="q"))
        elif fault == "reset":
            self._fault(reset=machine.total_activations - machine.fault_base[-1]
                        + data.draw(st.integers(1, 3), label="after"))
        elif fault == "host-kill":
            self.oracle.kill_after = data.draw(st.integers(1, 400), label="pulses")
        elif fault == "freeze":  # the board hangs in the command's first or second
            self._fault(freeze=machine.total_activations - machine.fault_base[-1]
                        + data.draw(st.integers(1, 2), label="after"))  # activation

    # ------------------------------------------------------------- commands
    @precondition(lambda self: self.needs_home)
    @rule()
    def refused_until_homed_then_home(self):
        moves = self.store.move_count("R")
        with pytest.raises(HardwareError, match="not homed"):
            self.executor.execute([[p] for p in self.store.robot("R").pose], {})
        assert self.store.move_count("R") == moves  # a refusal records nothing
        self.driver.home()
        self.executor.reconcile()
        self.needs_home = False

    @precondition(lambda self: not self.alarm and not self.needs_home)
    @rule(data=st.data(), planner=st.sampled_from(["astar", "optimal", "ga"]),
          preset=st.integers(1, 15), fault=st.sampled_from(FAULTS))
    def execute(self, data, planner, preset, fault):
        self.arm(data, fault)
        # half the goals at or next to points where plans may cross from one family to
        # the other (Environment 1's multi-path points), where the record drifted
        goal = [data.draw(st.one_of(st.integers(0, g.n_points - 1),
                                    st.sampled_from(self.crossings[k])), label=f"goal {k + 1}")
                for k, g in enumerate(self.graphs)]
        if planner == "astar" and self.env_kind == "cc" and self.n > 2:
            # a coupled robot's astar is the paper's over the whole body's configurations:
            # millions of expansions at 3-4 sections (a matter for the bench, not for the
            # record); optimal plans that body in about a second
            planner = "optimal"
        with Session.of_robot(self.db, "R", readonly=True) as session:
            result = session.plan(PlanQuery(planner=planner, goal=goal, seed=1,
                                            weights=preset_weights(preset).tolist()))
        if planner != "ga":  # reachable within the range: never refused, always reached
            assert result.reached, (goal, planner, preset)
        # a coupled robot's whole-body plan drives its sections in its move order
        outcome = self._drive(lambda: self.executor.execute(result.section_paths(),
                                                            result.recorded_plan()))
        if outcome is None:
            return
        self._after(outcome)
        if not outcome.aborted:  # at the plan's end, on its grid point, exactly unless
            # steps were lost within the tolerance on the way
            pose = self.store.robot("R").pose
            assert list(pose) == [p[-1] for p in result.section_paths()]
            slack = TOLERANCE_STEPS if self.lost_within else 0
            grid = [x for k in range(self.n)
                    for x in self.graphs[k].motor_position_tables()[0][pose[k]].tolist()]
            off = [abs(a - b) for a, b in zip(self.oracle.positions(), grid)]
            assert max(off) <= slack, (self.oracle.positions(), grid, pose)
        if self.lost_within and (self.port.machine.activations[self.lost_within[0]]
                                 >= self.lost_within[1]):
            self.lost_within = None

    @precondition(lambda self: not self.alarm and not self.needs_home)
    @rule(motor=st.integers(0, 7), steps=st.integers(-40, 40).filter(bool))
    def jog(self, motor, steps):
        self._fault(uart_corrupt=0.0, uart_drop=0.0)
        m = motor % (2 * self.n)
        here = self.oracle.positions()[m]
        section = self.oracle.sections[m // 2]
        if abs(here + steps) > 350 or (self.env_kind == 1 and not section.defined(m % 2)):
            return  # beyond the range (refused: tested apart), or a turn the model lacks
        outcome = self._drive(lambda: self.executor.jog(m, steps))
        if outcome is not None:
            self._after(outcome)

    def _drive(self, command):
        """The command's outcome; ``None`` where a fault hit the drive back to the grid
        point first (a reset: the board needs homing; lost steps beyond the tolerance:
        an alarm): the host refuses and says so (exit 1 from the CLI)."""
        boots = self.port.machine.boots
        try:
            return command()
        except HostKilled:  # the next host finds the board where it went on to
            self.host_killed += 1
            self.reconnect()
            return None
        except LinkStalled as exc:  # the board hung: power-cycled, then a new host
            assert self.port.machine.frozen, exc
            assert "frozen or gone" in str(exc), exc
            self.frozen += 1
            self._fault(freeze=None)
            boots = self.port.machine.boots
            if "state=" not in self.url:  # a board with a state file is power-cycled by
                self.port.machine.power_cycle()  # the next opening (what it saved)
            self.reconnect()
            assert self.port.machine.boots == boots + 1 and not self.port.machine.frozen
            return None
        except HardwareError as exc:
            if "could not return to the grid point" not in str(exc):
                raise
            status = self.driver.status()
            if self.port.machine.boots != boots and "reset" in str(exc):
                self.needs_home = True
            elif status["alarm"]:
                self.alarm = True
            else:
                raise
            return None
        finally:
            self._fault(freeze=None)  # a freeze armed for this command only

    @precondition(lambda self: self.alarm)
    @rule()
    def clear_the_alarm(self):
        self._fault(lost_steps=(), uart_corrupt=0.0, uart_drop=0.0)
        self.driver.home()
        self.driver.clear()
        self.executor.reconcile()
        self.alarm = bool(self.driver.status()["alarm"])

    @precondition(lambda self: "state=" in self.url)
    @rule()
    def a_second_host_is_refused(self):
        """Another host (a second terminal's ``crplan robot status``) while this one holds
        the board: refused in one line, exit 1, nothing sent, nothing recorded."""
        moves, shafts = self.store.move_count("R"), list(self.port.machine.shaft)
        with pytest.raises(PortBusy, match="in use by another host"):
            open_port(self.url)
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(["robot", "status", "--port", self.url, "--db", str(self.db),
                         "--robot", "R"])
        assert code == 1, err.getvalue()
        assert "in use by another host" in err.getvalue()
        assert len(err.getvalue().strip().splitlines()) == 1, err.getvalue()
        assert self.store.move_count("R") == moves
        assert self.port.machine.shaft == shafts
        self.second_hosts += 1

    @rule()
    def reconnect(self):
        """A new host session on the same board (the next command's connection)."""
        self._fault(uart_corrupt=0.0, uart_drop=0.0)
        self.oracle.kill_after = None
        try:
            self.driver.close()
        except HostKilled:  # pragma: no cover - a kill armed for a command never given
            pass
        if "state=" in self.url:  # the new host's port loads the board from its file
            self.port = open_port(self.url)
            self.oracle.attach(self.port.machine)
        self.driver = BoardDriver(self.port).connect()
        if not self.driver.status()["homed"]:  # after a reset
            self.driver.home()
            self.needs_home = False
        self.executor = Executor(self.driver, self.store, "R", self.graphs)
        self.executor.reconcile()
        # lost steps beyond the tolerance in the killed host's last activation: an alarm
        self.alarm = bool(self.driver.status()["alarm"])

    def _after(self, outcome) -> None:
        self.commands += 1
        status = self.driver.status()
        self.alarm = bool(status["alarm"])
        self.needs_home = not status["homed"] and not self.alarm
        if outcome.aborted and not self.alarm and "reset" not in (outcome.reason or ""):
            assert "refused" in (outcome.reason or ""), outcome.reason

    # ------------------------------------------------------------- invariants
    @invariant()
    def the_record_is_what_the_encoders_measured(self):
        if self.store is None:
            return
        status = self.driver.wait_idle()
        encoders = [int(x) for x in status["encoders"][:2 * self.n]]
        assert encoders == self.oracle.positions()  # the encoders read the shafts
        assert encoders == self.store.positions("R", self.graphs)
        pose = self.store.robot("R").pose
        on_grid = [self.graphs[k].motor_position_tables()[0][pose[k]].tolist()
                   == encoders[2 * k:2 * k + 2] for k in range(self.n)]
        for k, here in enumerate(on_grid):
            if here:  # the encoders put the tip exactly at the recorded pose's point
                tip = self.oracle.sections[k].tip(self.env_kind)
                point = self.graphs[k].points[pose[k]]
                assert np.allclose(tip, point, atol=1e-9), (k, tip, point)

    @invariant()
    def the_wear_is_what_the_shafts_turned(self):
        if self.store is None:
            return
        assert self.store.motor_steps("R").ravel().tolist() == self.oracle.turned

    @invariant()
    def the_export_adds_up(self):
        if self.store is None:
            return
        (robot,) = self.store.export()["robots"]
        moves = robot["moves"]
        total = np.zeros((self.n, 2), dtype=np.int64)
        for m in moves:
            total += np.array(m["motor_steps"], dtype=np.int64)
        assert total.tolist() == robot["motor_steps"]
        counts: dict[tuple[int, int, int], int] = {}
        for m in moves:
            for k, path in enumerate(m["paths"]):
                for u, v in zip(path, path[1:]):
                    key = (k + 1, min(u, v), max(u, v))
                    counts[key] = counts.get(key, 0) + 1
        assert counts == {(s["section"], s["u"], s["v"]): s["traversals"]
                          for s in robot["segments"]}


def test_generated_command_sequences_keep_one_truth():
    run_state_machine_as_test(RobotCommands, settings=settings(
        max_examples=30, stateful_step_count=10, deadline=None, derandomize=True,
        database=None, suppress_health_check=list(HealthCheck),
        phases=PHASES))


#: CRPLAN_SHRINK=0 skips shrinking (a long search when debugging a failure)
PHASES = tuple(p for p in Phase if p != Phase.shrink or os.environ.get("CRPLAN_SHRINK") != "0")


# ------------------------------------------------------------------ the oracle itself
@given(st.integers(-350, 350), st.integers(-350, 350))
@settings(max_examples=60, deadline=None, derandomize=True, database=None)
def test_the_oracles_tips_lie_on_the_section(s1, s2):
    for tip in (two_stage_tip(s1, s2, 1), two_stage_tip(s1, s2, 2)):
        assert math.isclose(float(np.linalg.norm(tip)), R_MM, rel_tol=1e-12)
    chord = float(np.linalg.norm(arc_tip(s1, s2)))
    assert chord <= R_MM + 1e-9  # an arc's chord is no longer than the arc


def test_the_oracle_refuses_a_family_switch():
    sec = Section(0, 0, None)
    for _ in range(70):
        sec.turn(0, 1, 1)  # motor 1 along its main arc
    for _ in range(TOLERANCE_STEPS + 1):
        sec.turn(1, 1, 1)  # then motor 2, beyond the tolerance: motor 1 first
    assert sec.family == 1
    with pytest.raises(AssertionError, match="no such move"):
        sec.turn(0, 1, 1)  # motor 1 again, off its main arc: not in the paper's model


# ------------------------------------------------------------------ the issue's sequence
#: Issue 25's sequence through Environment 1's multi-path points (astar, preset 7): the
#: record drifted at the second step (pose [82, 82], section 2's encoders [210, 140]).
SEQUENCE = ["3,14", "82,82", "50,47", "57,82", "1,102", "170,14", "82,82"]


def _sequence_on(board: str, tmp_path) -> list[dict]:
    from crplan.cli.main import main

    db = str(tmp_path / f"{board}.db")
    port = (f"sim://?state={tmp_path / 'board.json'}" if board == "python"
            else f"simavr://?state={tmp_path / 'harness'}&seed=1&speed=4")
    args = ["--port", port, "--db", db, "--robot", "R"]
    assert main(["wear", "init", "--db", db, "--robot", "R", "--env", "1",
                 "--sections", "2"]) == 0
    assert main(["robot", "home", *args]) == 0
    seen = []
    from crplan.robot import Robot

    try:
        for goal in SEQUENCE:
            assert main(["robot", "execute", *args, "--goal", goal, "--preset", "7",
                         "--json"]) == 0
            out = _json_of(main, ["robot", "status", *args, "--json"])
            with WearStore.open(db, readonly=True) as store:
                graphs = Robot(store, "R").environment.sections
                pose = store.robot("R").pose
                held = [graphs[k].motor_position_tables()[0][pose[k]].tolist() for k in (0, 1)]
            assert out["in_sync"] and out["encoders"] == out["recorded_positions"] == held
            assert list(pose) == [int(x) for x in goal.split(",")]  # node 170: a motor state
            seen.append({"goal": goal, "pose": list(pose), "encoders": out["encoders"],
                         "motor_steps": out["motor_steps"]})
    finally:
        if board == "firmware":
            from crplan.hardware.simavr_board import SimavrPort

            if (tmp_path / "harness.pty").exists():
                p = SimavrPort(port)
                p.shutdown()
                p.close()
    return seen


def _json_of(main, argv):
    import contextlib
    import io
    import json

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(argv) == 0
    return json.loads(buf.getvalue())


def test_the_issues_sequence_keeps_pose_and_encoders_together_on_both_boards(tmp_path):
    from crplan.hardware.simavr_board import unavailable

    python = _sequence_on("python", tmp_path)
    assert python[1]["pose"] == [82, 82] and python[1]["encoders"] == [[0, 0], [0, 0]]
    if unavailable():
        pytest.skip(f"the firmware half: {unavailable()}")
    assert _sequence_on("firmware", tmp_path) == python  # the same encoders and totals


# ------------------------------------------------------------------ both boards
@given(data=st.data())
@settings(max_examples=3, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
def test_generated_sequences_give_the_same_on_both_boards(tmp_path_factory, data):
    """Shorter sequences on the Python board and the firmware in simavr, each opened once
    with the same faults (counted from that opening on both): the same pose, encoders,
    motor totals and outcome after every command, in sync (the Python board's are checked
    against the oracle above)."""
    from crplan.app.session import EnvironmentSpec
    from crplan.hardware.simavr_board import unavailable
    from crplan.robot import Robot

    if unavailable():
        pytest.skip(f"the simavr board cannot run here: {unavailable()}")
    env = data.draw(st.sampled_from([1, 2]), label="env")
    sections = data.draw(st.sampled_from([1, 2, 3, 4]), label="sections")
    graph_points = 181 if env == 1 else 61
    steps = data.draw(st.lists(st.tuples(
        st.lists(st.integers(0, graph_points - 1), min_size=sections, max_size=sections),
        st.sampled_from(["astar", "optimal", "ga"]), st.integers(1, 15)),
        min_size=2, max_size=4), label="commands")
    faults = data.draw(st.sampled_from(["", "&uart-corrupt=0.01", "&lost-steps=1:1:2:1"]),
                       label="faults")
    seen = {}
    for board in ("python", "firmware"):
        db = tmp_path_factory.mktemp(board) / "f.db"
        with WearStore.create(db) as store:
            genv = EnvironmentSpec(env, sections=sections).build()
            store.add_robot("R", genv.sections[0], sections)
            url = (f"sim://?seed=2{faults}" if board == "python"
                   else f"simavr://?seed=2&speed=4{faults}")
            driver = BoardDriver(open_port(url, start=[0, 0, 0, 0])).connect()
            try:
                driver.home()
                executor = Executor(driver, store, "R", Robot(store, "R").environment.sections)
                out = []
                for goal, planner, preset in steps:
                    with Session.of_robot(db, "R", readonly=True) as session:
                        result = session.plan(PlanQuery(
                            planner=planner, goal=goal, seed=1,
                            weights=preset_weights(preset).tolist()))
                    outcome = executor.execute(result.section_paths(),
                                               result.recorded_plan())
                    encoders = executor.mine(driver.wait_idle()["encoders"])
                    assert executor.mismatch(encoders) is None
                    out.append((outcome.aborted, list(store.robot("R").pose), encoders,
                                store.motor_steps("R").tolist()))
                seen[board] = out
            finally:
                driver.close()
    assert seen["firmware"] == seen["python"]


def test_steps_lost_before_a_motor_reverses_are_counted_as_the_shaft_turned(tmp_path):
    """The review's case: motor 1 loses 2 steps in its first activation (+140), then the
    plan turns it back in the same execution; the host sends that activation to its
    absolute target from the measured 138 (-68 steps), and the store counts what the
    shaft turned (138 + 68 = 206), not the end state's difference signed by the last
    turn (which over-counted)."""
    from crplan.app.session import EnvironmentSpec
    from crplan.geometry.motor_states import nodes_at
    from crplan.robot import Robot

    with WearStore.create(tmp_path / "f.db") as store:
        genv = EnvironmentSpec(2, sections=1).build()
        store.add_robot("R", genv.sections[0], 1)
        port = open_port("sim://?seed=1&lost-steps=1:1:1:2", start=[0, 0, 0, 0])
        oracle = Oracle(port.machine, 1, 2)
        driver = BoardDriver(port).connect()
        try:
            driver.home()
            graph = Robot(store, "R").environment.sections[0]
            path = [int(nodes_at(graph, p)[0]) for p in
                    ([0, 0], [70, 0], [140, 0], [140, 70], [70, 70])]
            out = Executor(driver, store, "R", [graph]).execute([path], {"planner": "test"})
            assert not out.aborted
            assert oracle.turned[:2] == [140 - 2 + 68, 70]
            assert port.machine.shaft[:2] == [70, 70]  # on the goal's grid point
            assert store.motor_steps("R").ravel().tolist() == oracle.turned
        finally:
            driver.close()


def _robot_on_a_board(tmp_path, env=1, sections=2):
    from crplan.app.session import EnvironmentSpec
    from crplan.robot import Robot

    store = WearStore.create(tmp_path / "f.db")
    genv = EnvironmentSpec(env, sections=sections).build()
    store.add_robot("R", genv.sections[0], sections)
    port = open_port("sim://?seed=1", start=[0, 0, 0, 0])
    oracle = Oracle(port.machine, sections, env)
    driver = BoardDriver(port).connect()
    driver.home()
    graphs = Robot(store, "R").environment.sections
    return store, port, oracle, driver, Executor(driver, store, "R", graphs)


def test_a_plan_that_does_not_start_at_the_pose_is_refused_before_anything_moves(tmp_path):
    from crplan.errors import ParameterError
    from crplan.wear import intent_log

    store, port, oracle, driver, executor = _robot_on_a_board(tmp_path)
    try:
        with pytest.raises(ParameterError, match="plan from the pose; nothing sent"):
            executor.execute([[81, 64], [82]], {"planner": "test"})  # the pose is 82, 82
        assert port.machine.pulses == [0] * 8
        assert intent_log.intents(store, "R") == [] and store.move_count("R") == 0
    finally:
        driver.close()
        store.close()


def test_sync_records_what_it_can_measure_of_an_open_intent(tmp_path):
    """A host killed mid-move, then sync (not status): the intent's wear is measured and
    recorded, as a reconciliation would, not thrown away."""
    store, port, oracle, driver, executor = _robot_on_a_board(tmp_path)
    try:
        oracle.kill_after = 100
        with pytest.raises(HostKilled):
            executor.execute([[82, 57, 36, 19], [82]], {"planner": "test"})
        driver = BoardDriver(port).connect()
        executor = Executor(driver, store, "R", executor.envs)
        out = executor.sync()
        assert store.motor_steps("R").ravel().tolist() == oracle.turned
        assert executor.mismatch(driver.status()["encoders"]) is None
        assert out["closed_intents"] == []  # measured, not closed without wear
    finally:
        driver.close()
        store.close()


@pytest.mark.parametrize("order", [(2, 3), (3, 2)])
def test_the_way_back_to_the_grid_undoes_the_jogs_last_first(order):
    """Environment 1, from straight up: jog one motor of section 2, then the other; the
    two-stage model puts the tip by that order, so the drive back to the grid point
    (before the next plan) must turn the last-jogged motor first (the oracle fails any
    other order: it was motor 1 of the section first, whatever the jogs' order)."""
    machine = RobotCommands()
    machine.boot(env=1, sections=2, seed=0, state_file=False)
    try:
        for m in order:
            machine.jog(motor=m, steps=20)
        assert machine.oracle.positions() == [0, 0, 20, 20]
        assert machine.store.left_grid("R") == list(order)
        assert machine.executor.ready() == [0, 0, 0, 0]
        assert machine.store.left_grid("R") == []
        machine.the_record_is_what_the_encoders_measured()
        machine.the_wear_is_what_the_shafts_turned()
        machine.the_export_adds_up()
    finally:
        machine.teardown()
