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

from crplan.errors import MotorRangeError
from crplan.geometry.workspace import NO_POSITION, Environment
from crplan.hardware import protocol as P
from crplan.hardware.driver import BoardDriver
from crplan.hardware.errors import BoardReset, HardwareError
from crplan.wear import intent_log
from crplan.wear.store import Move, WearStore

HALF_RANGE = 350
#: With no report for this long (port clock), the host asks for the status.
KEEPALIVE_S = 2.0
#: With no acknowledgement for this long, the board is gone.
STALL_S = 10.0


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


def plan_edges(envs: Sequence[Environment], paths: Sequence[Sequence[int]]) -> list[Edge]:
    """The edges of a plan, section after section, in path order."""
    out = []
    for k, (env, path) in enumerate(zip(envs, paths)):
        p = np.asarray(path, dtype=np.int64)
        if len(p) < 2:
            continue
        eids = env.edge_ids(p[:-1], p[1:])
        for j, e in enumerate(eids):
            if e < 0:
                raise HardwareError(f"section {k + 1}: {p[j]}->{p[j + 1]} is not an edge")
            motor, steps = int(env.edge_motor[e]), int(env.edge_steps[e])
            out.append(Edge(k, j, motor, edge_sign(env, int(p[j]), int(p[j + 1]), motor,
                                                    steps) * steps))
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
            at_least: int = 0) -> Progress:
    """Where ``encoders`` put the robot along ``edges`` from ``start``: the first state
    (from ``at_least`` completed edges on) that they match, a grid point or part way
    through one edge (only that edge's motor off its start).

    >>> edges = [Edge(0, 0, 1, 70), Edge(0, 1, 2, -70)]
    >>> measure([0, 0, 0, 0], edges, [70, -30, 0, 0])
    Progress(completed=1, partial=-30)
    """
    enc = [int(x) for x in encoders]
    along = positions_along(start, edges)
    for i in range(at_least, len(edges) + 1):
        p = along[i]
        if enc == p:
            return Progress(i)
        if i == len(edges):
            break
        e = edges[i]
        m = e.board_motor
        rest_equal = all(enc[j] == p[j] for j in range(len(p)) if j != m)
        done = enc[m] - p[m]
        if rest_equal and done != 0 and (done > 0) == (e.steps > 0) and abs(done) < abs(e.steps):
            return Progress(i, done)
    raise HardwareError(f"encoders {enc} are not on the path of the intent (from {list(start)}, "
                        f"{len(edges)} edges): the robot moved outside it; nothing recorded")


def grid_positions(envs: Sequence[Environment], pose: Sequence[int]) -> list[list[int]]:
    """Every way the pose's points are held by the motors (one list of four per choice
    of motor-position table per section)."""
    per_section = []
    for env, index in zip(envs, pose):
        options = [[int(x) for x in t[index]] for t in env.motor_position_tables()
                   if NO_POSITION not in t[index]]
        per_section.append(options or [[0, 0]])
    out: list[list[int]] = [[]]
    for options in per_section:
        out = [a + b for a in out for b in options]
    return out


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
    """Executes plans of one robot of a store on one board, and reconciles its intents."""

    def __init__(self, driver: BoardDriver, store: WearStore, robot: str,
                 envs: Sequence[Environment]) -> None:
        self.driver = driver
        self.store = store
        self.robot = robot
        self.envs = list(envs)
        self.alarms: list[dict[str, Any]] = []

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
        return plan_edges(self.envs, plan["paths"])

    def record(self, intent: dict[str, Any], progress: Progress, encoders: Sequence[int],
               reason: str | None) -> None:
        """Record what the encoders measured of an intent (see the module docstring)."""
        plan = intent["plan"]
        paths = plan["paths"]
        edges = self.edges_of(plan)
        aborted = progress.completed < len(edges) or progress.partial != 0
        if self._stored_move(intent["id"]) is None:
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
                fitness=0.0 if aborted else float(plan.get("fitness", 0.0))))
        # steps the store cannot count from grid paths: a jog's, an activation cut short
        extra = [(e.section, e.motor, e.steps) for e in edges[:progress.completed]
                 if e.index < 0]
        if progress.partial:
            e = edges[progress.completed]
            extra.append((e.section, e.motor, progress.partial))
        grid = (intent.get("grid") if "jog" in plan
                else positions_along(intent["start"], edges)[progress.completed])
        intent_log.close_intent(
            self.store, self.robot, intent["id"], "aborted" if aborted else "done",
            {"completed_edges": progress.completed, "partial_steps": progress.partial,
             "reason": reason, "encoders": list(encoders), "grid": grid,
             "pose": list(self.store.robot(self.robot).pose)},
            encoders, extra)

    def reconcile(self) -> list[int]:
        """Close every open intent of the robot from the encoders (after a host crash or
        a board reset); returns their ids. Waits for the board to finish what it was
        given first: no motion lost."""
        closed = []
        for intent in intent_log.open_intents(self.store, self.robot):
            status = self.driver.wait_idle()
            progress = measure(intent["start"], self.edges_of(intent["plan"]),
                               status["encoders"])
            intent["grid"] = intent["plan"].get("grid")
            self.record(intent, progress, status["encoders"], "reconciled after reconnect")
            closed.append(intent["id"])
        return closed

    # ------------------------------------------------------------- executing
    def grid(self, encoders: Sequence[int]) -> list[int]:
        """Where the motors hold the store's pose (steps), after checking that the
        encoders agree with the store: the last measured positions must be theirs."""
        recorded = intent_log.positions(self.store, self.robot)
        pose = self.store.robot(self.robot).pose
        if recorded is not None and list(encoders) != recorded:
            raise HardwareError(f"encoders {list(encoders)} differ from the positions "
                                f"recorded for robot {self.robot!r} ({recorded}): "
                                f"it moved unrecorded; reconcile first")
        last = intent_log.last_result(self.store, self.robot)
        if last is not None and last.get("grid") is not None:
            if list(last.get("pose", pose)) != list(pose):
                raise HardwareError(f"robot {self.robot!r}'s pose in the store is {list(pose)} "
                                    f"but the robot was last driven to {last['pose']}: a move "
                                    f"was recorded without driving it (a dry run?)")
            return [int(x) for x in last["grid"]]
        if list(encoders) not in grid_positions(self.envs, pose):
            raise HardwareError(f"encoders {list(encoders)} do not hold robot "
                                f"{self.robot!r}'s pose {list(pose)} (motor positions "
                                f"{grid_positions(self.envs, pose)})")
        return list(encoders)

    def ready(self) -> list[int]:
        """The encoders, once the board may move: no alarm, no stop, on the pose's grid
        point (an activation cut short is first driven back to it, and recorded)."""
        status = self.driver.status()
        if status["alarm"] or status["stopped"]:
            what = f"in alarm ({status['alarm']})" if status["alarm"] else "stopped"
            raise HardwareError(f"board is {what}: home and clear it first "
                                f"('crplan robot clear')")
        encoders = status["encoders"]
        grid = self.grid(encoders)
        for m in [m for m in range(len(grid)) if grid[m] != encoders[m]]:
            out = self.jog(m, grid[m] - encoders[m], grid=grid, reason="back to the grid")
            if out.aborted:
                raise HardwareError(f"could not return to the grid point: {out.reason}")
            encoders = out.encoders
        return encoders

    def record_manual(self) -> int:
        """Record the board's MANUAL reports (joystick moves) as manual moves with their
        steps, in the order they came; returns how many."""
        count = 0
        while self.driver.manual:
            report = self.driver.manual.pop(0)
            m, steps = int(report["motor"]), int(report["steps"])
            encoders = [int(report[f"enc{i}"]) for i in range(len(self.envs) * 2)]
            encoders += [int(report[f"enc{i}"]) for i in range(len(encoders), 4)]
            start = list(encoders)
            start[m] -= steps
            grid = self.grid(start)
            pose = self.store.robot(self.robot).pose
            plan = {"planner": "manual", "params": {"joystick": True},
                    "paths": [[int(p)] for p in pose], "jog": [m, steps], "grid": grid}
            intent = intent_log.open_intent(self.store, self.robot, plan, [(m, steps)], start)
            self.record({"id": intent, "plan": plan, "start": start, "grid": grid},
                        Progress(1), encoders, "joystick")
            count += 1
        return count

    def jog(self, board_motor: int, steps: int, grid: Sequence[int] | None = None,
            reason: str = "jog") -> Outcome:
        """Turn one motor off the grid (recorded as a manual move with its steps)."""
        status = self.driver.status()
        grid = list(grid) if grid is not None else self.grid(status["encoders"])
        pose = self.store.robot(self.robot).pose
        plan = {"planner": "jog", "params": {"reason": reason},
                "paths": [[int(p)] for p in pose], "jog": [int(board_motor), int(steps)],
                "grid": grid}
        return self._run(plan, status["encoders"])

    def execute(self, paths: Sequence[Sequence[int]], plan: dict[str, Any]) -> Outcome:
        """Drive the board along ``paths`` and record what happened (see the module
        docstring). ``plan``: planner, params, weights, criteria, fitness (recorded)."""
        start = self.ready()
        plan = {**plan, "paths": [[int(i) for i in p] for p in paths]}
        return self._run(plan, start)

    def _run(self, plan: dict[str, Any], start: list[int]) -> Outcome:
        """Why this long: the send/receive loop, the abort paths (refusal, alarm, stop,
        reset) and the recording share the same local state; split, they would pass it
        all around.
        """
        edges = self.edges_of(plan)
        along = positions_along(start, edges)
        worst = max((abs(x) for p in along for x in p), default=0)
        if worst > HALF_RANGE:
            raise MotorRangeError(f"plan would drive a motor to {worst} steps from straight "
                                  f"up (at most {HALF_RANGE}); nothing sent")
        acts = activations(edges)
        intent_id = intent_log.open_intent(
            self.store, self.robot, plan, [(e.board_motor, e.steps) for e in edges], start)
        driver = self.driver
        driver.done.clear()
        sent = done = edges_done = 0
        move_seqs: dict[int, int] = {}
        reason: str | None = None
        quiet_since = driver.port.now()
        try:
            while done < len(acts) and reason is None:
                while sent < len(acts) and sent - done < driver.queue_depth:
                    m, s, _ = acts[sent]
                    move_seqs[driver.send("MOVE", act=sent + 1, motor=m, steps=s)] = sent
                    sent += 1
                before = len(driver.done)
                driver.pump()
                if len(driver.done) != before:
                    quiet_since = driver.port.now()
                elif driver.port.now() - quiet_since > KEEPALIVE_S:
                    # a data frame the board must answer: a reset board says NOSESSION
                    driver.replies.pop(driver.send("STATUS"), None)
                    quiet_since = driver.port.now()
                    if driver.port.now() - driver.link.last_progress > STALL_S:
                        raise HardwareError(f"board on {driver.port.url!r} stopped answering")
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
        if status["alarm"]:
            for a in self.alarms:
                a.setdefault("alarm", status["alarm"])
        progress = measure(start, edges, status["encoders"], at_least=edges_done)
        intent = {"id": intent_id, "plan": plan, "start": start, "grid": plan.get("grid")}
        self.record(intent, progress, status["encoders"], reason)
        sections = len(self.envs)
        return Outcome(
            intent=intent_id, edges=len(edges), activations=len(acts),
            completed_edges=progress.completed, completed_activations=done,
            aborted=reason is not None or progress.completed < len(edges),
            reason=reason, steps=progress.steps(edges, sections).tolist(),
            encoders=status["encoders"], alarms=list(self.alarms))
