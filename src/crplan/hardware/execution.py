"""From a plan to motor steps and back to the wear history.

A plan's paths become *edges* (one per path step: section, motor, signed steps, its sign
read from the workspace's motor-position tables), sent to the board as *activations*
(consecutive edges of one motor in one direction joined into one continuous move). Before
anything is sent the intent log records the execution; after the completion reports (or
an alarm, a stop, a board reset, a host crash) the encoders are read and the move is
recorded as they measured it:

- the edges completed, as a move of the store (:meth:`WearStore.execute`: motor totals,
  segments, pose; the intent's id in its parameters) -- one transaction;
- an activation cut short between grid points, with the intent's closing
  (:func:`crplan.wear.intent_log.close_intent`: those steps, the measured positions) --
  one transaction.

Where the encoders say the robot is along the intent's edges is :func:`measure`; it is
the only account of progress, for a clean run, an abort and a reconciliation alike.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from crplan.errors import MotorRangeError, ParameterError
from crplan.geometry.workspace import NO_POSITION, Environment
from crplan.hardware import protocol as P
from crplan.hardware.driver import BoardDriver, encoder_positions
from crplan.hardware.errors import BoardReset, HardwareError, LinkStalled, StateMismatch
from crplan.wear import intent_log
from crplan.wear.store import Move, WearStore, check_section_path, pose_positions

HALF_RANGE = P.HALF_RANGE
#: Steps an encoder may differ from where the board drove the motor (lost or gained
#: steps) and the activation still count as done: the firmware's and the board's.
TOLERANCE = P.POSITION_TOLERANCE_STEPS
#: Jogs toward the pose's grid point before a plan (steps lost on the way are retried).
RETURN_TRIES = 8
#: With no report for this long (port clock), the host asks for the status.
KEEPALIVE_S = 2.0


@dataclass(frozen=True)
class Edge:
    """One path step: section (from 0), its position in the path, motor (from 1), steps."""

    section: int
    index: int
    motor: int
    steps: int

    @property
    def board_motor(self) -> int:
        return 2 * self.section + self.motor - 1


def edge_sign(env: Environment, u: int, v: int, motor: int, steps: int) -> int:
    """+1 or -1: which way ``motor`` turns from point ``u`` to ``v``, read from the first
    motor-position table that has both points ``steps`` apart on that motor."""
    for table in env.motor_position_tables():
        a, b = table[u], table[v]
        if NO_POSITION in (*a, *b):
            continue
        d = b - a
        if abs(int(d[motor - 1])) == steps and not np.any(np.delete(d, motor - 1)):
            return 1 if d[motor - 1] > 0 else -1
    raise HardwareError(f"edge {u}->{v} (motor {motor}, {steps} steps): no motor-position "
                        f"table of {env.name} gives its direction")


def plan_edges(envs: Sequence[Environment], paths: Sequence[Sequence[int]],
               order: Sequence[int] | None = None) -> list[Edge]:
    """The edges of a plan in path order: section after section, or, with ``order`` (the
    section of each move, a whole-body plan's: its bodies pass the obstacles only in
    that order), interleaved as it says."""
    per_section: list[list[Edge]] = []
    for k, (env, path) in enumerate(zip(envs, paths)):
        p = np.asarray(path, dtype=np.int64)
        per_section.append([])
        if len(p) < 2:
            continue
        eids = env.edge_ids(p[:-1], p[1:])
        for j, e in enumerate(eids):
            if e < 0:
                raise HardwareError(f"section {k + 1}: {p[j]}->{p[j + 1]} is not an edge")
            motor, steps = int(env.edge_motor[e]), int(env.edge_steps[e])
            per_section[k].append(Edge(k, j, motor, edge_sign(
                env, int(p[j]), int(p[j + 1]), motor, steps) * steps))
    if order is None:
        return [e for edges in per_section for e in edges]
    counts = [len(edges) for edges in per_section]
    if [sum(1 for k in order if k == s) for s in range(len(per_section))] != counts or any(
            isinstance(k, bool) or not isinstance(k, int) for k in order):
        raise ParameterError(f"move order {list(order)[:20]}: expected the section (from 0) "
                             f"of each move, {counts} moves per section; nothing sent")
    nxt = [0] * len(per_section)
    out = []
    for k in order:
        out.append(per_section[k][nxt[k]])
        nxt[k] += 1
    return out


def activations(edges: Sequence[Edge]) -> list[tuple[int, int, int]]:
    """Board activations ``(board motor, signed steps, edges covered)``: runs of edges of
    one motor in one direction joined into one move."""
    out: list[tuple[int, int, int]] = []
    for e in edges:
        if out and out[-1][0] == e.board_motor and (out[-1][1] > 0) == (e.steps > 0):
            m, s, n = out[-1]
            out[-1] = (m, s + e.steps, n + 1)
        else:
            out.append((e.board_motor, e.steps, 1))
    return out


def positions_along(start: Sequence[int], edges: Sequence[Edge]) -> list[list[int]]:
    """Motor positions before each edge and after the last (``len(edges) + 1`` lists)."""
    out = [list(start)]
    for e in edges:
        p = list(out[-1])
        p[e.board_motor] += e.steps
        out.append(p)
    return out


@dataclass(frozen=True)
class Progress:
    """How far along its edges a robot is: ``completed`` edges, then ``partial`` signed
    steps into the next one."""

    completed: int
    partial: int = 0

    def steps(self, edges: Sequence[Edge], sections: int) -> np.ndarray:
        """Steps made per section per motor, shape (sections, 2)."""
        out = np.zeros((sections, 2), dtype=np.int64)
        for e in edges[:self.completed]:
            out[e.section, e.motor - 1] += abs(e.steps)
        if self.partial:
            e = edges[self.completed]
            out[e.section, e.motor - 1] += abs(self.partial)
        return out


def measure(start: Sequence[int], edges: Sequence[Edge], encoders: Sequence[int],
            at_least: int = 0, tolerance: int = 0) -> Progress:
    """Where ``encoders`` put the robot along ``edges`` from ``start``: the first state
    (from ``at_least`` completed edges on) that they match, a grid point (every motor
    within ``tolerance`` steps of it: steps lost or gained within what the board
    accepts) or part way through one edge (only that edge's motor off its start, short
    of its end by more than the tolerance).

    >>> edges = [Edge(0, 0, 1, 70), Edge(0, 1, 2, -70)]
    >>> measure([0, 0, 0, 0], edges, [70, -30, 0, 0])
    Progress(completed=1, partial=-30)
    >>> measure([0, 0, 0, 0], edges, [69, -68, 0, 0], tolerance=2)
    Progress(completed=2, partial=0)
    """
    enc = [int(x) for x in encoders]
    along = positions_along(start, edges)
    for i in range(at_least, len(edges) + 1):
        p = along[i]
        if all(abs(a - b) <= tolerance for a, b in zip(enc, p)):
            return Progress(i)
        if i == len(edges):
            break
        e = edges[i]
        m = e.board_motor
        rest_near = all(abs(enc[j] - p[j]) <= tolerance for j in range(len(p)) if j != m)
        done = enc[m] - p[m]
        if rest_near and (done > 0) == (e.steps > 0) and abs(done) < abs(e.steps) - tolerance:
            return Progress(i, done)
    raise HardwareError(f"encoders {enc} are not on the path of the intent (from {list(start)}, "
                        f"{len(edges)} edges, within {tolerance} steps): the robot moved "
                        f"outside it; nothing recorded ('crplan robot sync' takes the "
                        f"encoders as the truth)")


def grid_positions(envs: Sequence[Environment], pose: Sequence[int]) -> list[list[int]]:
    """Every way the pose's points are held by the motors (one list of two per section
    per choice of motor-position table; a robot's motor-state graph has one)."""
    per_section = []
    for env, index in zip(envs, pose):
        options = [[int(x) for x in t[index]] for t in env.motor_position_tables()
                   if NO_POSITION not in t[index]]
        per_section.append(options or [[0, 0]])
    out: list[list[int]] = [[]]
    for options in per_section:
        out = [a + b for a in out for b in options]
    return out


def off_grid_steps(start: Sequence[int], edges: Sequence[Edge], progress: Progress,
                   encoders: Sequence[int]) -> list[tuple[int, int, int]]:
    """The steps of an execution that its grid paths do not count, ``(section from 0,
    motor from 1, steps)``: a jog's edges, the part of an activation cut short, and
    where the encoders differ from the state ``progress`` names (within the tolerance),
    that difference, signed by the way the motor last turned (steps lost are
    subtracted, steps gained added). With these, the store's totals are what the
    encoders say the motors turned.

    >>> edges = [Edge(0, 0, 1, 70), Edge(0, 1, 2, -70)]
    >>> off_grid_steps([0, 0], edges, Progress(2), [68, -69])
    [(0, 1, -2), (0, 2, -1)]
    """
    out = [(e.section, e.motor, abs(e.steps)) for e in edges[:progress.completed]
           if e.index < 0]
    moved = list(edges[:progress.completed])
    target = positions_along(start, edges)[progress.completed]
    if progress.partial:
        e = edges[progress.completed]
        out.append((e.section, e.motor, abs(progress.partial)))
        moved.append(Edge(e.section, e.index, e.motor, progress.partial))
        target = list(target)
        target[e.board_motor] += progress.partial
    last_sign = {e.board_motor: (1 if e.steps > 0 else -1) for e in moved}
    for m, (got, want) in enumerate(zip(encoders, target)):
        if got != want:
            out.append((m // 2, m % 2 + 1, (int(got) - int(want)) * last_sign.get(m, 1)
                        if m in last_sign else abs(int(got) - int(want))))
    return out


def activation_targets(start: Sequence[int], acts: Sequence[tuple[int, int, int]]
                       ) -> list[int]:
    """Each activation's absolute target (its motor's position after it, steps): what its
    MOVE carries (the board drives the motor there from where its encoder last put it).

    >>> activation_targets([0, 70], [(0, -70, 1), (1, 35, 1), (0, 140, 2)])
    [-70, 105, 70]
    """
    here = [int(x) for x in start]
    out = []
    for motor, steps, _ in acts:
        here[motor] += steps
        out.append(here[motor])
    return out


def travelled(start: Sequence[int], done: Sequence[tuple[int, int, int]],
              reports: Sequence[Sequence[int]], final: Sequence[int],
              cut: tuple[int, int, int] | None) -> list[int]:
    """Steps each motor turned, measured: each completed activation's own travel (its
    DONE report's encoders against the state before it), then the travel of the
    activation cut short (``cut``, the final encoders), so that a motor that reverses
    within one execution after losing steps is counted as its shaft turned.

    >>> travelled([0, 0], [(0, 70, 1), (0, -70, 1)], [[68, 0], [-2, 0]], [-2, 0], None)
    [138, 0]
    """
    out = [0] * len(start)
    before = [int(x) for x in start]
    for (motor, _steps, _edges), after in zip(done, reports):
        out[motor] += abs(int(after[motor]) - before[motor])
        before = [int(x) for x in after]
    if cut is not None:
        out[cut[0]] += abs(int(final[cut[0]]) - before[cut[0]])
    return out


def travel_beyond_paths(travel: Sequence[int], edges: Sequence[Edge],
                        progress: Progress) -> list[tuple[int, int, int]]:
    """``Move.off_grid_steps`` from measured travel: what each motor turned beyond the
    steps the recorded grid paths count (a jog's steps, a cut activation's part, steps
    lost (negative) or gained within the tolerance)."""
    counted = [0] * len(travel)
    for e in edges[:progress.completed]:
        if e.index >= 0:
            counted[e.board_motor] += abs(e.steps)
    return [(m // 2, m % 2 + 1, t - c) for m, (t, c) in enumerate(zip(travel, counted))
            if t != c]


@dataclass
class Outcome:
    """What an execution did."""

    intent: int
    edges: int
    activations: int
    completed_edges: int
    completed_activations: int
    aborted: bool
    reason: str | None
    steps: list[list[int]]
    encoders: list[int]
    alarms: list[dict[str, Any]] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


class Executor:
    """Executes plans of one robot of a store on one board, and reconciles its intents.

    The robot's state is its motor positions: the recorded ones
    (:meth:`WearStore.positions`) must equal the encoders' before anything is planned or
    sent (:meth:`check_sync`); ``crplan robot sync`` takes the encoders as the truth
    where they do not (:meth:`sync`).
    """

    def __init__(self, driver: BoardDriver, store: WearStore, robot: str,
                 envs: Sequence[Environment]) -> None:
        self.driver = driver
        self.store = store
        self.robot = robot
        self.envs = list(envs)
        self.check_sections(robot, len(self.envs))
        self.motors = 2 * len(self.envs)
        self.alarms: list[dict[str, Any]] = []

    @staticmethod
    def check_sections(robot: str, sections: int) -> None:
        """Refuse a robot the board cannot drive (before the board is touched)."""
        if 2 * sections > P.MOTORS:
            raise ParameterError(f"robot {robot!r} has {sections} sections: the board "
                                 f"drives {P.MOTORS} motors ({P.MOTORS // 2} sections)")

    def mine(self, encoders: Sequence[int]) -> list[int]:
        """The robot's motors' values of the board's (two per section); an unreadable
        encoder is an error, never a position."""
        out = [int(x) for x in encoders[:self.motors]]
        if P.ENCODER_UNREADABLE in out:
            m = out.index(P.ENCODER_UNREADABLE)
            raise HardwareError(f"encoder of section {m // 2 + 1} motor {m % 2 + 1} is "
                                f"unreadable ({P.ENCODER_UNREADABLE}): check its wiring; "
                                f"nothing recorded")
        return out

    # ------------------------------------------------------------- the invariant
    def recorded_positions(self) -> list[int]:
        """The motor positions the store holds for the robot (steps, two per section)."""
        return self.store.positions(self.robot, self.envs)

    def mismatch(self, encoders: Sequence[int]) -> str | None:
        """One line saying how the encoders and the store disagree, ``None`` if they do
        not (the encoders' resolution is one step: equal means equal)."""
        enc, rec = self.mine(encoders), self.recorded_positions()
        if enc == rec:
            return None
        pose = list(self.store.robot(self.robot).pose)
        return (f"robot {self.robot!r}: encoders {enc} differ from the recorded motor "
                f"positions {rec} (pose {pose}) by {[a - b for a, b in zip(enc, rec)]} "
                f"steps; nothing planned or sent ('crplan robot sync' takes the encoders "
                f"as the truth)")

    def check_sync(self, encoders: Sequence[int]) -> None:
        """Refuse (:class:`StateMismatch`) unless the encoders equal the record."""
        why = self.mismatch(encoders)
        if why is not None:
            raise StateMismatch(why)

    def sync(self) -> dict[str, Any]:
        """Take the encoders as the truth: open intents recorded where the encoders are
        on their path (as a reconciliation does), closed without wear where they are not
        (how far they got is unknown), then the pose set to the motor state the encoders
        hold (the nearest grid point where they are between grid points: the next
        execution drives back to it) and the difference logged as a ``sync`` move."""
        from crplan.geometry.motor_states import nearest_node, nodes_at

        status = self.driver.wait_idle()
        enc = self.mine(status["encoders"])
        closed = []
        for intent in intent_log.open_intents(self.store, self.robot):
            try:  # what can be measured along the intent is recorded, with its wear
                progress = measure(self.mine(intent["start"]), self.edges_of(intent["plan"]),
                                   enc, tolerance=TOLERANCE)
                self.record(intent, progress, enc, "reconciled by sync")
            except HardwareError:  # off its path: how far it got is unknown
                intent_log.close_intent(self.store, self.robot, intent["id"], "aborted",
                                        {"reason": "closed by sync: the encoders taken as "
                                         "the truth", "encoders": enc}, enc,
                                        keep_positions=True)
                closed.append(intent["id"])
        before, pose = self.recorded_positions(), list(self.store.robot(self.robot).pose)
        if enc == before and not closed:
            return {"synced": False, "pose": pose, "positions": enc, "closed_intents": []}
        new_pose = []
        for k, env in enumerate(self.envs):
            here = enc[2 * k:2 * k + 2]
            hits = nodes_at(env, here)
            if pose[k] in hits:
                new_pose.append(pose[k])
            elif len(hits):  # several: Environment 1's families; the lowest (motor 1 first)
                new_pose.append(int(hits[0]))
            else:
                new_pose.append(nearest_node(env, here, prefer=pose[k]))
        move = self.store.sync(self.robot, self.envs, new_pose, enc, {
            "from_pose": pose, "from_positions": before, "positions": enc,
            "difference": [a - b for a, b in zip(enc, before)], "closed_intents": closed})
        return {"synced": True, "move": move, "pose": new_pose, "positions": enc,
                "from_pose": pose, "from_positions": before, "closed_intents": closed}

    # ------------------------------------------------------------- recording
    def _stored_move(self, intent: int) -> dict[str, Any] | None:
        for m in self.store.moves(self.robot):
            if m["params"].get("intent") == intent:
                return m
        return None

    def edges_of(self, plan: dict[str, Any]) -> list[Edge]:
        """An intent's edges: its paths' (a plan), or one off the grid (a jog)."""
        if "jog" in plan:
            m, steps = plan["jog"]
            return [Edge(m // 2, -1, m % 2 + 1, int(steps))]
        return plan_edges(self.envs, plan["paths"], plan.get("order"))

    def record(self, intent: dict[str, Any], progress: Progress, encoders: Sequence[int],
               reason: str | None, travel: list[int] | None = None) -> None:
        """Record what the encoders measured of an intent (see the module docstring).
        Nothing moved (the board refused the first activation): the intent is closed and
        no move recorded. ``travel``: the steps each motor turned, measured activation by
        activation (:func:`travelled`); without it (a reconciliation) they are inferred
        from the end state (:func:`off_grid_steps`)."""
        plan = intent["plan"]
        paths = plan["paths"]
        edges = self.edges_of(plan)
        enc = self.mine(encoders)
        start = self.mine(intent["start"])
        aborted = progress.completed < len(edges) or progress.partial != 0
        moved = progress.completed > 0 or progress.partial != 0 or enc != start
        if moved and self._stored_move(intent["id"]) is None:
            reached = [0] * len(paths)
            for e in edges[:progress.completed]:
                if e.index >= 0:
                    reached[e.section] = e.index + 1
            params = {**plan.get("params", {}), "intent": intent["id"],
                      "measured": True, "aborted": aborted}
            if "jog" in plan:
                params["jog"] = plan["jog"]
            if aborted:
                params.update(reason=reason, completed_edges=progress.completed,
                              partial_steps=progress.partial)
            self.store.execute(self.robot, self.envs, Move(
                paths=[list(p[:r + 1]) for p, r in zip(paths, reached)],
                planner=plan.get("planner", "manual"), params=params,
                weights=plan.get("weights"), criteria=None if aborted else plan.get("criteria"),
                fitness=0.0 if aborted else float(plan.get("fitness", 0.0)),
                off_grid_steps=tuple(
                    off_grid_steps(start, edges, progress, enc) if travel is None
                    else travel_beyond_paths(travel, edges, progress)),
                positions=tuple(enc)))
        intent_log.close_intent(
            self.store, self.robot, intent["id"], "aborted" if aborted else "done",
            {"completed_edges": progress.completed, "partial_steps": progress.partial,
             "reason": reason, "encoders": enc, "recorded": moved,
             "pose": list(self.store.robot(self.robot).pose)}, enc)

    def reconcile(self) -> list[int]:
        """Close every open intent of the robot from the encoders (after a host crash or
        a board reset); returns their ids. Waits for the board to finish what it was
        given first: no motion lost."""
        closed = []
        for intent in intent_log.open_intents(self.store, self.robot):
            status = self.driver.wait_idle()
            progress = measure(self.mine(intent["start"]), self.edges_of(intent["plan"]),
                               self.mine(status["encoders"]), tolerance=TOLERANCE)
            self.record(intent, progress, status["encoders"], "reconciled after reconnect")
            closed.append(intent["id"])
        return closed

    # ------------------------------------------------------------- executing
    def grid(self, encoders: Sequence[int]) -> list[int]:
        """Where the motors hold the store's pose (steps), after checking that the
        encoders agree with the store (:meth:`check_sync`)."""
        self.check_sync(encoders)
        return pose_positions(self.envs, self.store.robot(self.robot).pose)

    def _refuse_unless_ready(self, status: dict[str, Any]) -> None:
        if status["alarm"] or status["stopped"]:
            what = f"in alarm ({status['alarm']})" if status["alarm"] else "stopped"
            raise HardwareError(f"board is {what}: home and clear it first "
                                f"('crplan robot clear'); nothing sent")
        if not status.get("homed", True):
            raise HardwareError("board is not homed: 'crplan robot home' first; nothing sent")
        if self.mine(status["positions"]) != self.mine(status["encoders"]):
            # the board takes its encoder into its count at the end of every activation
            # (protocol 4); where they differ still (a shaft turned while the board was
            # idle), homing reads the encoders into them, so the board's steps and its
            # check of the next activation start from the truth
            self.driver.home()

    def ready(self) -> list[int]:
        """The robot's encoders, once the board may move: no alarm, no stop, homed, in
        sync with the store, on the pose's grid point (a robot stopped between grid
        points, or off by steps lost within the tolerance, is first driven back to it,
        and that recorded)."""
        status = self.driver.status()
        self._refuse_unless_ready(status)
        encoders = self.mine(status["encoders"])
        grid = self.grid(encoders)
        for _ in range(RETURN_TRIES):
            if encoders == grid:
                return encoders
            # the motor that left the grid last goes back first: Environment 1's two-stage
            # model defines the tip by the order the motors turned (SPEC §2)
            last_first = [*reversed(self.store.left_grid(self.robot)), *range(len(grid))]
            m = next(m for m in last_first if 0 <= m < len(grid) and grid[m] != encoders[m])
            out = self._jog(m, grid[m] - encoders[m], encoders, reason="back to the grid")
            if out.aborted:
                raise HardwareError(f"could not return to the grid point: {out.reason}")
            encoders = self.mine(out.encoders)  # steps may be lost on the way back too
        raise HardwareError(f"could not return to the grid point {grid} (encoders "
                            f"{encoders} after {RETURN_TRIES} tries); nothing sent")

    def record_manual(self) -> int:
        """Record the board's MANUAL reports (joystick moves) as manual moves with their
        steps, in the order they came; returns how many."""
        count = 0
        while self.driver.manual:
            report = self.driver.manual.pop(0)
            m, steps = int(report["motor"]), int(report["steps"])
            encoders = encoder_positions(report)[:self.motors]
            start = list(encoders)
            start[m] -= steps
            pose = self.store.robot(self.robot).pose
            plan = {"planner": "manual", "params": {"joystick": True},
                    "paths": [[int(p)] for p in pose], "jog": [m, steps]}
            intent = intent_log.open_intent(self.store, self.robot, plan, [(m, steps)], start)
            self.record({"id": intent, "plan": plan, "start": start},
                        Progress(1), encoders, "joystick")
            count += 1
        return count

    def jog(self, board_motor: int, steps: int, reason: str = "jog") -> Outcome:
        """Turn one of the robot's motors off the grid (recorded as a manual move with
        its steps, as the encoders measured them). Checked first: a motor of the robot,
        a non-zero number of steps, within the range; the board ready and in sync."""
        if not 0 <= board_motor < self.motors:
            raise ParameterError(f"motor {board_motor}: robot {self.robot!r} has board "
                                 f"motors 0..{self.motors - 1}")
        if isinstance(steps, bool) or not isinstance(steps, int) or steps == 0:
            raise ParameterError(f"steps {steps!r}: expected a non-zero whole number of "
                                 f"steps; nothing sent")
        status = self.driver.status()
        self._refuse_unless_ready(status)
        encoders = self.mine(status["encoders"])
        self.check_sync(encoders)
        return self._jog(board_motor, steps, encoders, reason)

    def _jog(self, board_motor: int, steps: int, encoders: list[int], reason: str) -> Outcome:
        pose = self.store.robot(self.robot).pose
        plan = {"planner": "jog", "params": {"reason": reason},
                "paths": [[int(p)] for p in pose], "jog": [int(board_motor), int(steps)]}
        return self._run(plan, encoders)

    def execute(self, paths: Sequence[Sequence[int]], plan: dict[str, Any]) -> Outcome:
        """Drive the board along ``paths`` and record what happened (see the module
        docstring). ``plan``: planner, params, weights, criteria, fitness (recorded)."""
        plan = {**plan, "paths": [[int(i) for i in p] for p in paths]}
        pose = self.store.robot(self.robot).pose
        if len(plan["paths"]) != len(self.envs) or any(
                not p or p[0] != q for p, q in zip(plan["paths"], pose)):
            raise ParameterError(f"plan starts at {[p[0] if p else None for p in plan['paths']]}"
                                 f" but robot {self.robot!r} is at {list(pose)}: plan from the "
                                 f"pose; nothing sent")
        for k, (env, path) in enumerate(zip(self.envs, plan["paths"])):
            check_section_path(k, env, path)
        self._check_range(pose_positions(self.envs, pose), self.edges_of(plan))
        start = self.ready()  # only now may the board move (back to the grid point)
        return self._run(plan, start)

    @staticmethod
    def _check_range(start: Sequence[int], edges: Sequence[Edge]) -> None:
        worst = max((abs(x) for p in positions_along(start, edges) for x in p), default=0)
        if worst > HALF_RANGE:
            raise MotorRangeError(f"plan would drive a motor to {worst} steps from straight "
                                  f"up (at most {HALF_RANGE}); nothing sent")

    def _run(self, plan: dict[str, Any], start: list[int]) -> Outcome:
        """Why this long: the send/receive loop, the abort paths (refusal, alarm, stop,
        reset) and the recording share the same local state; split, they would pass it
        all around.
        """
        edges = self.edges_of(plan)
        self._check_range(start, edges)
        acts = activations(edges)
        intent_id = intent_log.open_intent(
            self.store, self.robot, plan, [(e.board_motor, e.steps) for e in edges], start)
        driver = self.driver
        driver.done.clear()
        sent = done = edges_done = 0
        move_seqs: dict[int, int] = {}
        reason: str | None = None
        quiet_since = driver.port.now()
        targets = activation_targets(start, acts)
        try:
            while done < len(acts) and reason is None:
                while sent < len(acts) and sent - done < driver.queue_depth:
                    m = acts[sent][0]
                    if any(acts[j][0] == m for j in range(done, sent)):
                        # its motor's last activation not measured yet: the board bases
                        # a MOVE on the encoder only where none of its motor is queued
                        break
                    move_seqs[driver.send("MOVE", act=sent + 1, motor=m,
                                          target=targets[sent])] = sent
                    sent += 1
                before = len(driver.done)
                driver.pump()
                if len(driver.done) != before:
                    quiet_since = driver.port.now()
                elif driver.port.now() - quiet_since > KEEPALIVE_S:
                    # a data frame the board must answer: a reset board says NOSESSION
                    driver.replies.pop(driver.send("STATUS"), None)
                    quiet_since = driver.port.now()
                for seq in [q for q in move_seqs if q in driver.replies]:
                    code = driver.replies.pop(seq)[1]["code"]
                    if code != P.OK and reason is None:
                        reason = f"board refused activation {move_seqs[seq] + 1}: " \
                                 f"{P.REPLY_CODES.get(code, code)}"
                    del move_seqs[seq]
                while done + 1 in driver.done and reason is None:
                    report = driver.done[done + 1]
                    if report["result"] != P.DONE_OK:
                        reason = f"activation {done + 1}: {P.DONE_RESULTS[report['result']]}"
                        if report["result"] == P.DONE_ALARM:
                            m = acts[done][0]
                            self.alarms.append({"activation": done + 1, "section": m // 2 + 1,
                                                "motor": m % 2 + 1})
                        break
                    edges_done += acts[done][2]
                    done += 1
                if driver.board_reset:
                    raise BoardReset("board reset")
            status = driver.wait_idle()
        except BoardReset:
            reason = f"board reset during activation {done + 1}"
            driver.connect()
            status = driver.wait_idle()
        except LinkStalled as exc:  # a frozen board: nothing can be measured now
            raise LinkStalled(f"{exc}; intent {intent_id} stays open: the next connection "
                              f"('crplan robot status') measures and records what the board "
                              f"did") from None
        if status["alarm"]:
            for a in self.alarms:
                a.setdefault("alarm", status["alarm"])
        final = self.mine(status["encoders"])
        progress = measure(start, edges, final, at_least=edges_done, tolerance=TOLERANCE)
        intent = {"id": intent_id, "plan": plan, "start": start}
        reports = [encoder_positions(driver.done[a])[:self.motors] for a in range(1, done + 1)]
        self.record(intent, progress, status["encoders"], reason,
                    travel=travelled(start, acts[:done], reports, final,
                                     acts[done] if done < len(acts) else None))
        sections = len(self.envs)
        return Outcome(
            intent=intent_id, edges=len(edges), activations=len(acts),
            completed_edges=progress.completed, completed_activations=done,
            aborted=reason is not None or progress.completed < len(edges),
            reason=reason, steps=progress.steps(edges, sections).tolist(),
            encoders=self.mine(status["encoders"]), alarms=list(self.alarms))
