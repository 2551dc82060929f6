"""The store's export adds up: over random histories of moves (grid paths, off-grid
steps of jogs and cut-short activations, signed corrections for steps lost within the
tolerance, syncs), the moves' motor steps sum to the motor totals and the moves' paths
count the segments, exactly."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from crplan.geometry.environments import build_environment
from crplan.wear.store import Move, WearStore

ENV = build_environment(2)


def _walk(rng: np.random.Generator, start: int, steps: int) -> list[int]:
    path = [start]
    for _ in range(steps):
        path.append(int(rng.choice(ENV.neighbours(path[-1]))))
    return path


@given(seed=st.integers(0, 2**32 - 1),
       kinds=st.lists(st.sampled_from(["path", "jog", "lost", "sync"]), max_size=12))
@settings(max_examples=40, deadline=None, derandomize=True, database=None)
def test_moves_add_up_to_the_totals(tmp_path_factory, seed, kinds):
    rng = np.random.default_rng(seed)
    db = tmp_path_factory.mktemp("store") / "f.db"
    with WearStore.create(db) as store:
        store.add_robot("r", ENV, sections=2)
        envs = [ENV, ENV]
        for kind in kinds:
            pose = store.robot("r").pose
            if kind == "path":
                paths = [_walk(rng, p, int(rng.integers(0, 5))) for p in pose]
                store.execute("r", envs, Move(paths=paths))
            elif kind == "jog":  # off the grid: one motor, its steps as their size
                store.execute("r", envs, Move(paths=[[p] for p in pose], off_grid_steps=(
                    (int(rng.integers(2)), int(rng.integers(1, 3)), int(rng.integers(1, 40))),)))
            elif kind == "lost":  # a grid path that lost steps within the tolerance
                paths = [_walk(rng, p, 1) for p in pose]
                store.execute("r", envs, Move(paths=paths, off_grid_steps=(
                    (0, int(ENV.edge_motor[ENV.edge_ids([paths[0][0]], [paths[0][1]])[0]]),
                     -int(rng.integers(1, 3))),)))
            else:
                store.sync("r", envs, [int(rng.integers(ENV.n_points)) for _ in pose],
                           [0, 0, 0, 0], {"difference": [1, 2, 3, 4]})
        (robot,) = store.export()["robots"]
        total = np.zeros((2, 2), dtype=np.int64)
        counts: dict[tuple[int, int, int], int] = {}
        for m in robot["moves"]:
            total += np.array(m["motor_steps"], dtype=np.int64)
            for k, path in enumerate(m["paths"]):  # a sync's: one point each, no segment
                for u, v in zip(path, path[1:]):
                    key = (k + 1, min(u, v), max(u, v))
                    counts[key] = counts.get(key, 0) + 1
        assert total.tolist() == robot["motor_steps"]
        assert counts == {(s["section"], s["u"], s["v"]): s["traversals"]
                          for s in robot["segments"]}
        assert (np.array(robot["motor_steps"]) >= 0).all()
