"""``crplan serve``: a small local web app on the same view.

Pick a robot, set AHP judgements (live weights and CR), click a goal point, compare the
paths of ga, astar and optimal, and execute one: the wear store records it and the wear
colours update. Every request is validated: bad input is a 4xx with a message.
"""

from __future__ import annotations

import json
import threading
from importlib import resources
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, Response
from pydantic import BaseModel, ConfigDict, Field, field_validator

from crplan.app.session import EnvironmentSpec, Fleet, PlanQuery
from crplan.app.weights import ahp_from_judgements, resolve_weights
from crplan.decision.criteria import DEFAULT_CRITERIA
from crplan.errors import CrplanError
from crplan.geometry.environments import parse_kind
from crplan.web.figure import robot_figure

APP_PLANNERS = ("ga", "astar", "optimal")


class Judgements(BaseModel):
    model_config = ConfigDict(extra="forbid")
    judgements: dict[str, float] = Field(
        description='pairs "A:B" -> V (A is V times as important as B); missing pairs = 1')
    allow_inconsistent: bool = False


class PlanRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")
    robot: str
    goal: list[int]
    judgements: dict[str, float] | None = None
    weights: list[float] | None = None
    planners: list[str] = list(APP_PLANNERS)
    seed: int = 1


class ExecuteRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")
    robot: str
    planner: str
    paths: list[list[int]]
    weights: list[float]
    fitness: float = 0.0

    @field_validator("weights")
    @classmethod
    def one_per_criterion(cls, v: list[float]) -> list[float]:
        if len(v) != len(DEFAULT_CRITERIA):
            raise ValueError(f"expected {len(DEFAULT_CRITERIA)} weights, one per criterion "
                             f"({', '.join(DEFAULT_CRITERIA)})")
        return v


class NewRobot(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=64)
    env: int | str
    sections: int = Field(ge=1, le=4)

    @field_validator("env")
    @classmethod
    def registered_kind(cls, v: int | str) -> int | str:
        return parse_kind(v)  # its ParameterError is a ValueError: a 422 naming the kinds


def _page() -> str:
    """The app's page, with the criteria it judges and shows filled in."""
    html = resources.files("crplan.web").joinpath("app.html").read_text()
    return html.replace("__CRITERIA__", json.dumps(list(DEFAULT_CRITERIA)))


def create_app(db: str | Path) -> FastAPI:
    """The app on wear store ``db`` (created, with a demo robot, if it has none)."""
    app = FastAPI(title="crplan", docs_url=None, redoc_url=None)
    lock = threading.RLock()  # worker threads share the stores: one request at a time
    fleet = Fleet.create(db)
    if not fleet.robots():
        fleet.add_robot("demo", EnvironmentSpec(1, sections=2))
    _add_error_handlers(app)
    _add_pages(app)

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
            return _plan(fleet, req)

    @app.post("/api/execute")
    def execute(req: ExecuteRequest) -> dict[str, Any]:
        with lock:
            session = fleet.session(req.robot)
            if req.planner not in APP_PLANNERS:
                raise CrplanError(f"planner {req.planner!r}: expected one of "
                                  f"{', '.join(APP_PLANNERS)}")
            move_id = session.record(req.planner, req.paths, req.weights, req.fitness)
            return {"move_id": move_id, "pose": list(session.start),
                    "motor_steps": session.motor_steps().tolist()}

    return app


def _add_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(CrplanError)
    async def crplan_error(_: Request, exc: CrplanError) -> JSONResponse:
        return JSONResponse({"error": str(exc)}, status_code=400)

    @app.exception_handler(RequestValidationError)
    async def bad_request(_: Request, exc: RequestValidationError) -> JSONResponse:
        first = exc.errors()[0] if exc.errors() else {}
        where = ".".join(str(x) for x in first.get("loc", ()))
        # a validator's ValueError sits in the details' context: sent as its message
        detail = jsonable_encoder(exc.errors(), custom_encoder={Exception: str})
        return JSONResponse({"error": f"{where}: {first.get('msg', 'invalid request')}",
                             "detail": detail}, status_code=422)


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


def _plan(fleet: Fleet, req: PlanRequest) -> dict[str, Any]:
    """Each of the request's planners from the robot's pose to its goal, same weights
    (the request's, else from its judgements; none given: all pairs equal)."""
    session = fleet.session(req.robot)
    if req.weights is not None:
        weights = resolve_weights(weights=req.weights)
    else:
        weights = resolve_weights(judgements=req.judgements or {})
    if not req.planners or any(p not in APP_PLANNERS for p in req.planners):
        raise CrplanError(f"planners {req.planners}: expected some of {', '.join(APP_PLANNERS)}")
    out = []
    for name in req.planners:
        res = session.plan(PlanQuery(name, goal=req.goal, weights=weights, seed=req.seed))
        out.append({"planner": name, "fitness": res.fitness, "reached": res.reached,
                    "criteria": res.criteria_totals(), "seconds": res.seconds,
                    "paths": [s.path for s in res.sections]})
    return {"weights": weights, "start": list(session.start), "goal": req.goal, "plans": out}


def serve(db: str | Path, host: str = "127.0.0.1", port: int = 8765) -> None:
    import uvicorn

    uvicorn.run(create_app(db), host=host, port=port, log_level="warning")
