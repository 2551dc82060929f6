"""``crplan serve``: a small local web app on the same view.

Pick a robot, set AHP judgements (live weights and CR), click a goal point, compare the
paths of ga, astar and optimal, and execute one: the wear store records it and the wear
colours update. Every request is validated: bad input is a 4xx with a message.
"""

from __future__ import annotations

import threading
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, Response
from pydantic import BaseModel, ConfigDict, Field

from crplan.decision.ahp import CRITERIA, ahp_weights, matrix_from_judgements
from crplan.errors import CrplanError
from crplan.planners import make_planner
from crplan.robot import Robot
from crplan.wear.store import Move, WearStore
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
    weights: list[float] = Field(min_length=4, max_length=4)
    fitness: float = 0.0


class NewRobot(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=64)
    env: int = Field(ge=1, le=2)
    sections: int = Field(ge=1, le=4)


def _weights_from_judgements(judgements: dict[str, float], allow: bool) -> Any:
    items = {}
    for pair, value in judgements.items():
        if pair.count(":") != 1:
            raise CrplanError(f"judgement {pair!r}: expected A:B with A, B among "
                              f"{', '.join(CRITERIA)}")
        a, b = pair.split(":")
        items[(a.strip(), b.strip())] = float(value)
    matrix = matrix_from_judgements(items, CRITERIA, fill_equal=True)
    return ahp_weights(matrix, CRITERIA, allow_inconsistent=allow)


def create_app(db: str | Path) -> FastAPI:
    """The app on wear store ``db`` (created, with a demo robot, if it has none)."""
    app = FastAPI(title="crplan", docs_url=None, redoc_url=None)
    lock = threading.RLock()  # worker threads share the stores: one request at a time
    with WearStore.create(db) as store:
        if not store.robots():
            from crplan.geometry.environments import build_environment

            store.add_robot("demo", build_environment(1), sections=2)
    robots: dict[str, Robot] = {}

    def robot(name: str) -> Robot:
        if name not in robots:
            store = WearStore.open(db)
            try:
                robots[name] = Robot(store, name)
            except CrplanError:
                store.close()
                raise
        return robots[name]

    @app.exception_handler(CrplanError)
    async def crplan_error(_: Request, exc: CrplanError) -> JSONResponse:
        return JSONResponse({"error": str(exc)}, status_code=400)

    @app.exception_handler(RequestValidationError)
    async def bad_request(_: Request, exc: RequestValidationError) -> JSONResponse:
        first = exc.errors()[0] if exc.errors() else {}
        where = ".".join(str(x) for x in first.get("loc", ()))
        return JSONResponse({"error": f"{where}: {first.get('msg', 'invalid request')}",
                             "detail": exc.errors()}, status_code=422)

    @app.get("/", response_class=HTMLResponse)
    def page() -> str:
        return resources.files("crplan.web").joinpath("app.html").read_text()

    @app.get("/favicon.ico")
    def favicon() -> Response:
        return Response(status_code=204)

    @app.get("/static/plotly.min.js")
    def plotly() -> Response:
        js = resources.files("plotly").joinpath("package_data/plotly.min.js").read_bytes()
        return Response(js, media_type="application/javascript")

    @app.get("/api/robots")
    def list_robots() -> dict[str, Any]:
        with WearStore.open(db) as s:
            return {"robots": [{"name": r.name, "environment": r.environment,
                                "sections": r.sections, "pose": list(r.pose)}
                               for r in s.robots()]}

    @app.post("/api/robots")
    def add_robot(req: NewRobot) -> dict[str, Any]:
        from crplan.geometry.environments import build_environment

        with lock, WearStore.open(db) as s:
            s.add_robot(req.name, build_environment(req.env), req.sections)
        return {"name": req.name}

    @app.get("/api/view")
    def view(robot_name: str = "demo") -> dict[str, Any]:
        with lock:
            return _view(robot_name)

    def _view(robot_name: str) -> dict[str, Any]:
        r = robot(robot_name)
        wear = [r.store.segment_traversals(robot_name, k, env)
                for k, env in enumerate(r.environment.sections)]
        fig = robot_figure(r.environment, r.pose, (), wear, f"robot {robot_name}")
        return {"figure": fig, "pose": list(r.pose),
                "points": [e.n_points for e in r.environment.sections],
                "total_traversals": int(sum(int(w.sum()) for w in wear))}

    @app.post("/api/ahp")
    def ahp(req: Judgements) -> dict[str, Any]:
        return _weights_from_judgements(req.judgements, req.allow_inconsistent).as_dict()

    @app.post("/api/plan")
    def plan(req: PlanRequest) -> dict[str, Any]:
        with lock:
            return _plan(req)

    def _plan(req: PlanRequest) -> dict[str, Any]:
        r = robot(req.robot)
        if req.weights is not None:
            if len(req.weights) != 4 or any(not np.isfinite(w) or w < 0 for w in req.weights):
                raise CrplanError(f"weights {req.weights}: expected four numbers >= 0")
            weights = list(req.weights)
        else:
            weights = [float(w) for w in
                       _weights_from_judgements(req.judgements or {}, False).weights]
        unknown = [p for p in req.planners if p not in APP_PLANNERS]
        if unknown or not req.planners:
            raise CrplanError(f"planners {req.planners}: expected some of "
                              f"{', '.join(APP_PLANNERS)}")
        out = []
        for name in req.planners:
            res = r.plan(make_planner(name), req.goal, weights, seed=req.seed)
            out.append({"planner": name, "fitness": res.fitness, "reached": res.reached,
                        "criteria": res.criteria_totals(), "seconds": res.seconds,
                        "paths": [s.path for s in res.sections]})
        return {"weights": weights, "start": list(r.pose), "goal": req.goal, "plans": out}

    @app.post("/api/execute")
    def execute(req: ExecuteRequest) -> dict[str, Any]:
        with lock:
            return _execute(req)

    def _execute(req: ExecuteRequest) -> dict[str, Any]:
        r = robot(req.robot)
        if req.planner not in APP_PLANNERS:
            raise CrplanError(f"planner {req.planner!r}: expected one of "
                              f"{', '.join(APP_PLANNERS)}")
        move_id = r.store.execute(req.robot, r.environment.sections, Move(
            paths=req.paths, planner=req.planner, weights=req.weights, fitness=req.fitness))
        return {"move_id": move_id, "pose": list(r.pose),
                "motor_steps": r.store.motor_steps(req.robot).tolist()}

    return app


def serve(db: str | Path, host: str = "127.0.0.1", port: int = 8765) -> None:
    import uvicorn

    uvicorn.run(create_app(db), host=host, port=port, log_level="warning")
