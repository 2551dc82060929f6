"""``crplan serve``: a small local web app on the same view.

Pick a robot, set AHP judgements (live weights and CR), click a goal point, compare the
paths of ga, astar and optimal, and execute one: the wear store records it and the wear
colours update. Every request is validated (pydantic models, then the application
layer): bad input is a 4xx with a one-line message, never a 500. ``/api/execute``
takes a plan this server issued (by its ``plan_id``; one that stops short of its goal
is refused), or client paths that the session checks against the robot's environment,
pose and motor range and scores itself; with ``--board`` it drives the board through
the intent log and records what the encoders measured (the CLI's one execution path),
without one it is a dry run and says so (recorded as planned, marked ``dry_run`` in
the move's parameters, as ``crplan plan --execute`` without ``--port`` does).
"""

from __future__ import annotations

import contextlib
import json
import math
import secrets
import threading
import weakref
from collections import OrderedDict
from collections.abc import AsyncIterator, Callable
from contextlib import AbstractAsyncContextManager
from importlib import resources
from pathlib import Path
from typing import Annotated, Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, Response
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    StrictInt,
    StrictStr,
    field_validator,
    model_validator,
)
from starlette.exceptions import HTTPException

from crplan.app.session import EnvironmentSpec, Fleet, PlanQuery
from crplan.app.validate import MAX_PATH_POINTS, MAX_SEED, ROBOT_NAME_RULE, check_robot_name
from crplan.app.weights import MAX_JUDGEMENTS, MAX_WEIGHT, ahp_from_judgements, resolve_weights
from crplan.decision.criteria import DEFAULT_CRITERIA
from crplan.errors import CrplanError
from crplan.geometry.environments import parse_kind
from crplan.web.figure import robot_figure

APP_PLANNERS = ("ga", "astar", "optimal")


#: Plans kept for ``/api/execute`` by id (the oldest are forgotten first).
MAX_ISSUED_PLANS = 256

# strict: JSON true is not 1, and 3.0 is not the index 3 (a whole number is still a float)
Finite = Annotated[float, Field(allow_inf_nan=False, strict=True)]
Weight = Annotated[float, Field(ge=0, le=MAX_WEIGHT, allow_inf_nan=False, strict=True)]
Index = Annotated[int, Field(ge=0, le=2**31, strict=True)]
#: Robot names in requests: the fleet's rule (new robots) or any printable name of at
#: most 128 characters (robots made by other programs); unknown names are a 400.
RobotName = Annotated[str, Field(min_length=1, max_length=128, pattern=r"^[^\x00-\x1f\x7f]+$")]


class Judgements(BaseModel):
    model_config = ConfigDict(extra="forbid")
    judgements: dict[str, Finite] = Field(
        description='pairs "A:B" -> V (A is V times as important as B); missing pairs = 1',
        max_length=MAX_JUDGEMENTS)
    allow_inconsistent: StrictBool = False


class PlanRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")
    robot: RobotName
    goal: list[Index] = Field(min_length=1, max_length=64)
    judgements: dict[str, Finite] | None = Field(None, max_length=MAX_JUDGEMENTS)
    weights: list[Weight] | None = Field(None, max_length=64)
    planners: list[str] = Field(list(APP_PLANNERS), max_length=len(APP_PLANNERS))
    seed: int = Field(1, ge=0, le=MAX_SEED, strict=True)


class ExecuteRequest(BaseModel):
    """A plan this server issued (``plan_id``), or ``planner``, ``paths`` and ``weights``
    (checked against the robot and scored by the server; ``fitness`` is ignored)."""

    model_config = ConfigDict(extra="forbid")
    robot: RobotName
    plan_id: str | None = Field(None, max_length=64)
    planner: str | None = Field(None, max_length=64)
    paths: list[Annotated[list[Index], Field(min_length=1, max_length=MAX_PATH_POINTS)]] | None = (
        Field(None, min_length=1, max_length=64))
    weights: list[Weight] | None = None
    fitness: Finite = 0.0

    @field_validator("weights")
    @classmethod
    def one_per_criterion(cls, v: list[float] | None) -> list[float] | None:
        if v is not None and len(v) != len(DEFAULT_CRITERIA):
            raise ValueError(f"expected {len(DEFAULT_CRITERIA)} weights, one per criterion "
                             f"({', '.join(DEFAULT_CRITERIA)})")
        return v

    @model_validator(mode="after")
    def plan_or_paths(self) -> ExecuteRequest:
        given = [self.planner, self.paths, self.weights]
        if self.plan_id is None and any(v is None for v in given):
            raise ValueError("give a plan_id from /api/plan, or planner, paths and weights")
        if self.plan_id is not None and any(v is not None for v in given):
            raise ValueError("give a plan_id or planner, paths and weights, not both")
        return self


class NewRobot(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=64, description=ROBOT_NAME_RULE)
    env: StrictInt | StrictStr
    sections: int = Field(ge=1, le=4, strict=True)

    @field_validator("name")
    @classmethod
    def safe_name(cls, v: str) -> str:
        return check_robot_name(v)  # its ParameterError is a ValueError: a 422 with the rule

    @field_validator("env")
    @classmethod
    def registered_kind(cls, v: int | str) -> int | str:
        if isinstance(v, str) and len(v) > 64:
            raise ValueError("expected a registered workspace kind")
        return parse_kind(v)  # its ParameterError is a ValueError: a 422 naming the kinds


class SceneRequest(BaseModel):
    """A scene (SPEC §10's JSON: obstacles, body_radius) for a robot; with ``goal``, a
    whole-body plan from the robot's pose to that configuration around the obstacles
    (shown, not executed)."""

    model_config = ConfigDict(extra="forbid")
    robot: RobotName
    scene: dict[str, Any]
    goal: list[Index] | None = Field(None, min_length=1, max_length=64)
    planner: str = Field("optimal", max_length=64)
    weights: list[Weight] | None = Field(None, max_length=64)


def _page() -> str:
    """The app's page, with the criteria it judges and shows filled in."""
    html = resources.files("crplan.web").joinpath("app.html").read_text()
    return html.replace("__CRITERIA__", json.dumps(list(DEFAULT_CRITERIA)))


def create_app(db: str | Path, board: str | None = None) -> FastAPI:
    """The app on wear store ``db`` (created, with a demo robot, if it has none); with
    ``board`` (a port URL: /dev/ttyACM0, sim://, simavr://), ``/api/live`` reports the
    board's encoders live. The app's robots' stores close when it shuts down (its
    lifespan: ``with TestClient(app)``, or the server stopping). A bad ``board`` URL is
    refused here (:func:`crplan.hardware.ports.check_port_url`), before the store is
    made: it was every ``/api/live``'s error."""
    if board is not None:
        from crplan.hardware.ports import check_port_url

        check_port_url(board)
    lock = threading.RLock()  # worker threads share the stores: one request at a time
    fleet = Fleet.create(db)
    on_close: list[Callable[[], None]] = []
    app = FastAPI(title="crplan", docs_url=None, redoc_url=None,
                  lifespan=_closing(fleet, lock, on_close))
    issued: OrderedDict[str, tuple[str, Any]] = OrderedDict()  # plan id -> (robot, plan)
    if not fleet.robots():
        fleet.add_robot("demo", EnvironmentSpec(1, sections=2))
    _add_error_handlers(app)
    _add_pages(app)
    live_board = _LiveBoard(app, board)
    on_close.append(live_board.forget)  # the board's port (and its lock) too
    _add_live(app, fleet, lock, live_board)
    _add_scene(app, fleet, lock)

    @app.get("/api/robots")
    def list_robots() -> dict[str, Any]:
        return {"robots": [{"name": r.name, "environment": r.environment,
                            "sections": r.sections, "pose": list(r.pose)}
                           for r in fleet.robots()]}

    @app.post("/api/robots")
    def add_robot(req: NewRobot) -> dict[str, Any]:
        with lock:
            fleet.add_robot(req.name, EnvironmentSpec(req.env, sections=req.sections))
        return {"name": req.name}

    @app.get("/api/view")
    def view(robot_name: str = "demo") -> dict[str, Any]:
        if not 0 < len(robot_name) <= 128 or not robot_name.isprintable():
            raise CrplanError(f"robot name {robot_name[:80]!r}: expected 1..128 printable "
                              f"characters")
        with lock:
            session = fleet.session(robot_name)
            wear = session.segment_traversals()
            fig = robot_figure(session.environment, session.start, (), wear,
                               f"robot {robot_name}")
            return {"figure": fig, "pose": list(session.start),
                    "points": [e.n_points for e in session.environment.sections],
                    "total_traversals": int(sum(int(w.sum()) for w in wear))}

    @app.post("/api/ahp")
    def ahp(req: Judgements) -> dict[str, Any]:
        return ahp_from_judgements(req.judgements,
                                   allow_inconsistent=req.allow_inconsistent).as_dict()

    @app.post("/api/plan")
    def plan(req: PlanRequest) -> dict[str, Any]:
        with lock:
            out, results = _plan(fleet, req)
            for entry, result in zip(out["plans"], results):
                plan_id = secrets.token_hex(8)
                issued[plan_id] = (req.robot, result)
                entry["plan_id"] = plan_id
            while len(issued) > MAX_ISSUED_PLANS:
                issued.popitem(last=False)
            return out

    _add_execute(app, fleet, lock, issued, live_board)

    return app


def _add_execute(app: FastAPI, fleet: Fleet, lock: Any,
                 issued: OrderedDict[str, tuple[str, Any]], board: _LiveBoard) -> None:
    """``POST /api/execute`` (see the module docstring)."""
    live_board = board

    @app.post("/api/execute")
    def execute(req: ExecuteRequest) -> dict[str, Any]:
        """Everything checked first; with a board, driven through the intent log and
        recorded as its encoders measured; without one, a dry run (recorded as planned,
        marked ``dry_run``; refused for a robot a board has driven)."""
        with lock:
            session = fleet.session(req.robot)
            if req.plan_id is not None:
                robot, result = issued.get(req.plan_id, (None, None))
                if robot != req.robot or result is None:
                    raise CrplanError(f"plan_id {req.plan_id!r}: not a plan this server "
                                      f"issued for robot {req.robot!r} (plan again)")
                if not result.reached:
                    raise CrplanError(f"the {result.planner} plan stops short of its goal "
                                      f"(the paper's GA may): nothing executed")
                paths, plan = result.section_paths(), result.recorded_plan()
            else:
                if req.planner not in APP_PLANNERS:
                    raise CrplanError(f"planner {req.planner!r}: expected one of "
                                      f"{', '.join(APP_PLANNERS)}")
                paths, criteria, fitness = session.score(req.paths or [], req.weights or [])
                plan = {"planner": req.planner, "params": {}, "weights": req.weights,
                        "criteria": criteria, "fitness": fitness}
            out: dict[str, Any] = {"planner": plan["planner"], "paths": paths}
            if board.url is None:  # the CLI's plan --execute without --port: as planned
                if req.plan_id is not None:
                    move_id = session.execute(result)
                else:
                    move_id = session.record(req.planner, paths, req.weights or [])
                out.update(dry_run=True, move_id=move_id, message=(
                    f"dry run of {plan['planner']}: no board (crplan serve --board URL "
                    f"drives one); recorded as planned (move {move_id}), nothing driven"))
            else:
                outcome = live_board.execute(fleet.db, req.robot, session, paths, plan)
                out.update(dry_run=False, execution=outcome.as_dict(),
                           message=(f"executed {plan['planner']}: {outcome.completed_activations}"
                                    f" of {outcome.activations} activations"
                                    + (f"; aborted: {outcome.reason}" if outcome.aborted
                                       else "")))
            for key in [k for k, (r, _) in issued.items() if r == req.robot]:
                del issued[key]  # the pose moved: the robot's other plans are stale
            out.update(pose=list(session.start), motor_steps=session.motor_steps().tolist())
            return out


def _closing(fleet: Fleet, lock: Any, on_close: list[Callable[[], None]]
             ) -> Callable[[FastAPI], AbstractAsyncContextManager[None]]:
    """The app's lifespan: the fleet's stores (and ``on_close``'s) are closed when the app
    shuts down."""

    @contextlib.asynccontextmanager
    async def lifespan(_: FastAPI) -> AsyncIterator[None]:
        try:
            yield
        finally:
            with lock:
                for close in on_close:
                    close()
                fleet.close()

    return lifespan


def _add_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(CrplanError)
    async def crplan_error(_: Request, exc: CrplanError) -> JSONResponse:
        # bad input 400; the board's refusal, alarm or disagreement with the store 409
        code = 409 if getattr(exc, "exit_code", 2) == 1 else 400
        return JSONResponse({"error": str(exc)}, status_code=code)

    @app.exception_handler(HTTPException)
    async def http_error(_: Request, exc: HTTPException) -> JSONResponse:
        # FastAPI's own refusals (a body it cannot parse, an unknown route): the same
        # one-line JSON error as the app's
        return JSONResponse({"error": " ".join(str(exc.detail).split())[:500]},
                            status_code=exc.status_code, headers=exc.headers)

    @app.exception_handler(RequestValidationError)
    async def bad_request(_: Request, exc: RequestValidationError) -> JSONResponse:
        errors = exc.errors()
        detail = [{"loc": [str(x) for x in e.get("loc", ())], "msg": str(e.get("msg", "")),
                   "type": str(e.get("type", ""))} for e in errors[:20]]
        first = detail[0] if detail else {"loc": [], "msg": "invalid request"}
        where = ".".join(first["loc"])
        return JSONResponse({"error": f"{where}: {first['msg']}"[:500], "detail": detail},
                            status_code=422)


class _LiveBoard:
    """The board the app drives (``crplan serve --board URL``), opened on first use and
    kept open, closed with the app."""

    def __init__(self, app: FastAPI, url: str | None) -> None:
        self.app, self.url = app, url
        self.driver: Any = None

    def get(self) -> Any:
        if self.driver is None:
            from crplan.hardware.driver import BoardDriver
            from crplan.hardware.ports import open_port

            driver = BoardDriver(open_port(self.url))
            try:
                driver.connect()
            except BaseException:
                driver.close()  # the port's lock too: the next request opens it again
                raise
            self.driver = driver
            weakref.finalize(self.app, driver.close)  # the port closes with the app
        return self.driver

    def forget(self) -> None:
        """After an error on the link: the next request reconnects."""
        driver, self.driver = self.driver, None
        if driver is not None:
            try:
                driver.close()
            except (OSError, CrplanError):
                pass

    def executor(self, store: Any, robot: str, session: Any) -> Any:
        from crplan.hardware.execution import Executor

        return Executor(self.get(), store, robot, session.environment.sections)

    def execute(self, db: Any, robot: str, session: Any, paths: list[list[int]],
                plan: dict[str, Any]) -> Any:
        """Reconcile, check the invariant, drive, record (the CLI's one path)."""
        from crplan.hardware.errors import HardwareError, LinkTimeout, ProtocolError
        from crplan.wear.store import WearStore

        with WearStore.open(db) as store:
            try:
                executor = self.executor(store, robot, session)
                executor.reconcile()
                return executor.execute(paths, plan)
            except (OSError, LinkTimeout, ProtocolError) as exc:  # the link: reconnect next
                self.forget()
                raise HardwareError(f"board {self.url!r}: {exc}") from None


def _add_live(app: FastAPI, fleet: Fleet, lock: Any, board: _LiveBoard) -> None:
    """``GET /api/live?robot_name=R``: the robot's stored pose and motor positions beside,
    where the app was started with a board, the board's encoders per section, whether
    they agree (the app refuses to execute where they do not), whether it is homed,
    moving or in alarm (``{"connected": false}`` without a board). An unreachable board
    answers 503."""

    @app.post("/api/home")
    def home() -> dict[str, Any]:
        """Home the board (read its absolute encoders into its counts), as ``crplan robot
        home`` does."""
        if board.url is None:
            raise CrplanError("no board: crplan serve --board URL drives one")
        from crplan.hardware.errors import HardwareError

        with lock:
            try:
                board.get().home()
                return {"homed": bool(board.get().status()["homed"])}
            except (HardwareError, OSError) as exc:
                board.forget()
                raise HardwareError(f"board {board.url!r}: {exc}") from None

    @app.get("/api/live")
    def live(robot_name: str = "demo") -> Any:
        if not 0 < len(robot_name) <= 128 or not robot_name.isprintable():
            raise CrplanError(f"robot name {robot_name[:80]!r}: expected 1..128 printable "
                              f"characters")
        if board.url is None:
            return {"connected": False}
        from crplan.hardware.errors import HardwareError

        with lock:
            session = fleet.session(robot_name)
            try:
                status = board.get().status()
                executor = board.executor(session.robot.store, robot_name, session)
                encoders = executor.mine(status["encoders"])
                recorded = executor.recorded_positions()
                mismatch = executor.mismatch(status["encoders"])
            except (HardwareError, OSError) as exc:
                board.forget()
                return JSONResponse({"error": f"board {board.url!r}: {exc}"}, status_code=503)
            n = session.environment.n_sections
            return {"connected": True, "board": board.url, "pose": list(session.start),
                    "recorded_positions": [recorded[2 * k:2 * k + 2] for k in range(n)],
                    "encoders": [encoders[2 * k:2 * k + 2] for k in range(n)],
                    "in_sync": mismatch is None, "mismatch": mismatch,
                    "homed": status["homed"], "moving": status["moving"],
                    "alarm": status["alarm"]}


#: What one ``POST /api/scene`` may ask of the server: obstacles (the CLI takes up to
#: ``scene.MAX_OBSTACLES``) and whole-body expansions (one request must not hold the
#: server for minutes).
MAX_API_OBSTACLES = 100
MAX_API_EXPANSIONS = 2_000_000


def _add_scene(app: FastAPI, fleet: Fleet, lock: Any) -> None:
    """``POST /api/scene``: the robot's body among a scene's obstacles (a plotly figure;
    a pose that collides is shown, with its negative clearance); with a goal, the
    whole-body plan to it, animated. A bad scene, more than :data:`MAX_API_OBSTACLES`
    obstacles, a colliding goal, an unknown planner, or no path within
    :data:`MAX_API_EXPANSIONS` expansions is a 400 naming the value."""

    @app.post("/api/scene")
    def scene_view(req: SceneRequest) -> dict[str, Any]:
        from crplan.geometry.body import Body
        from crplan.geometry.scene import Scene
        from crplan.web.scene_view import BodyPlan, check_view_size, scene_figure

        scene = Scene.from_dict(req.scene)
        if scene.n_obstacles > MAX_API_OBSTACLES:
            raise CrplanError(f"scene of {scene.n_obstacles} obstacles: expected at most "
                              f"{MAX_API_OBSTACLES} here (crplan plan --scene takes more)")
        with lock:
            session = fleet.session(req.robot)
            genv, pose = session.environment, list(session.start)
            # the robot's wear: its plans price it, as the command line's do
            wear = session.robot.wear() if req.goal is not None else None
        check_view_size(genv.sections[0])
        body = Body(genv.sections[0], genv.n_sections, scene)
        plans, plan = [], None
        if req.goal is not None:
            from crplan.planners.coupled import WHOLE_BODY_PLANNERS
            from crplan.planners.whole_body import plan_whole_body

            if req.planner not in WHOLE_BODY_PLANNERS:
                raise CrplanError(f"planner {req.planner!r}: expected one of "
                                  f"{', '.join(WHOLE_BODY_PLANNERS)}")
            weights = None if req.weights is None else resolve_weights(weights=req.weights)
            # the robot's plan from its pose with its wear: crplan plan --scene --db's
            # (Robot.plan_among), planned outside the lock
            result = plan_whole_body(body, req.planner, pose, goal=req.goal, weights=weights,
                                     wear=wear, max_expansions=MAX_API_EXPANSIONS)
            plan = result.as_dict()
            plans = [BodyPlan(f"{req.planner} F={result.fitness:.1f}",
                              [list(st) for st in result.states])]
        title = (f"robot {req.robot} among {scene.n_obstacles} "
                 f"obstacle{'' if scene.n_obstacles == 1 else 's'}")
        return _json_safe({"figure": scene_figure(body, plans, pose, title), "pose": pose,
                           "clearance_mm": body.clearance_of_indices(pose), "plan": plan})


def _json_safe(value: Any) -> Any:
    """``value`` with every non-finite number as ``None`` (JSON has no infinity: a scene
    without obstacles has an infinite clearance)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def _add_pages(app: FastAPI) -> None:
    @app.get("/", response_class=HTMLResponse)
    def page() -> str:
        return _page()

    @app.get("/favicon.ico")
    def favicon() -> Response:
        return Response(status_code=204)

    @app.get("/static/plotly.min.js")
    def plotly() -> Response:
        js = resources.files("plotly").joinpath("package_data/plotly.min.js").read_bytes()
        return Response(js, media_type="application/javascript")


def _plan(fleet: Fleet, req: PlanRequest) -> tuple[dict[str, Any], list[Any]]:
    """Each of the request's planners from the robot's pose to its goal, same weights
    (the request's, else from its judgements; none given: all pairs equal)."""
    session = fleet.session(req.robot)
    if req.weights is not None:
        weights = resolve_weights(weights=req.weights)
    else:
        weights = resolve_weights(judgements=req.judgements or {})
    if not req.planners or any(p not in APP_PLANNERS for p in req.planners):
        raise CrplanError(f"planners {req.planners}: expected some of {', '.join(APP_PLANNERS)}")
    planners = list(dict.fromkeys(req.planners))  # each planner once
    # (a coupled robot's whole-body searches capped as the scene route's: one request
    # must not hold the server, under its lock, for minutes)
    queries = [PlanQuery(name, goal=req.goal, weights=weights, seed=req.seed,
                         whole_body_expansions=MAX_API_EXPANSIONS) for name in planners]
    whole = {q.planner: session.whole_body(q) for q in queries}
    if len(set(whole.values())) > 1:  # a coupled robot: two F side by side would mislead
        if "planners" in req.model_fields_set:
            apart = [p for p, w in whole.items() if not w]
            raise CrplanError(
                f"planners {planners}: on robot {req.robot!r}, whose sections are coupled, "
                f"{', '.join(p for p, w in whole.items() if w)} plan the whole body and "
                f"{', '.join(apart)} section by section, under another F; expected "
                f"planners of one kind (plan {', '.join(apart)} on its own)")
        queries = [q for q in queries if whole[q.planner]]  # the default: the whole body's
    for q in queries:
        session.check(q)
    out, results = [], []
    for q in queries:
        res = session.plan(q)
        results.append(res)
        out.append({"planner": q.planner, "fitness": res.fitness, "reached": res.reached,
                    "criteria": res.criteria_totals(), "seconds": res.seconds,
                    "paths": res.section_paths(), "whole_body": session.whole_body(q)})
    return ({"weights": weights, "start": list(session.start), "goal": req.goal,
             "plans": out}, results)


def listen(host: str, port: int) -> Any:
    """A socket bound to ``host:port`` and listening, or a :class:`CrplanError` naming
    why not (an empty or unknown host, a port in use or not allowed): checked before
    the store is made, and handed to the server, so it binds only where asked.

    Examples
    --------
    >>> sock = listen("127.0.0.1", 0); sock.close()
    """
    import socket

    if not isinstance(host, str) or not host.strip() or host != host.strip():
        raise CrplanError(f"host {host!r}: expected an address to listen on, e.g. 127.0.0.1 "
                          f"(loopback) or 0.0.0.0 (every interface, on purpose)")
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port < 65536:
        raise CrplanError(f"port {port!r}: expected 1..65535")
    try:
        family, kind, proto, _, address = socket.getaddrinfo(
            host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)[0]
    except (OSError, UnicodeError, ValueError) as exc:
        raise CrplanError(f"host {host!r}: cannot be resolved "
                          f"({getattr(exc, 'strerror', None) or exc})") from None
    sock = socket.socket(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
        sock.listen(128)
    except OSError as exc:
        sock.close()
        raise CrplanError(f"cannot listen on {host}:{port}: "
                          f"{exc.strerror or exc}") from None
    return sock


def serve(db: str | Path, host: str = "127.0.0.1", port: int = 8765,
          board: str | None = None, sock: Any = None) -> None:
    """Serve the app on ``sock`` (from :func:`listen`; made here when not given)."""
    import uvicorn

    sock = sock if sock is not None else listen(host, port)
    config = uvicorn.Config(create_app(db, board), log_level="warning")
    uvicorn.Server(config).run(sockets=[sock])
