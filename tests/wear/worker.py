"""A child process that executes random plans against a wear store (for crash and
concurrency tests).

Usage: ``python worker.py DB ROBOT N SEED [--report] [--hold-at K]`` (``N < 0``: forever).

``--report`` prints ``moved`` on stdout after each committed move, so that a parent can
follow the child's progress instead of guessing it from the time. ``--hold-at K`` stops
the child inside the transaction of its move K (counted from 0), after every write and
just before ``COMMIT``: it prints ``holding`` and waits for a signal there, so a parent
can kill it with a move written but not committed.
"""

import signal
import sqlite3
import sys

import numpy as np

from crplan.robot import Robot
from crplan.wear.store import Move, WearStore


def main() -> None:
    db, robot_name, n, seed = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    options = sys.argv[5:]
    report = "--report" in options
    hold_at = int(options[options.index("--hold-at") + 1]) if "--hold-at" in options else -1
    holding = [False]  # set while the move to hold at is being executed

    def on_statement(sql: str) -> None:
        if holding[0] and sql.strip().upper().startswith("COMMIT"):
            print("holding", flush=True)
            while True:  # until the parent's SIGKILL
                signal.pause()

    real_connect = sqlite3.connect

    def connect(*args, **kwargs):  # the store's connection, traced
        conn = real_connect(*args, **kwargs)
        conn.set_trace_callback(on_statement)
        return conn

    sqlite3.connect = connect
    rng = np.random.default_rng(seed)
    store = WearStore.open(db)
    robot = Robot(store, robot_name)
    envs = robot.environment.sections
    done = 0
    while n < 0 or done < n:
        # read the pose and write the move in one transaction is the store's job; here the
        # pose can change between reading it and executing (other writers): retry then.
        pose = robot.pose
        paths = []
        for env, start in zip(envs, pose):
            path = [int(start)]
            for _ in range(int(rng.integers(1, 6))):
                nb = env.neighbours(path[-1])
                path.append(int(nb[rng.integers(len(nb))]))
            paths.append(path)
        holding[0] = done == hold_at
        try:
            store.execute(robot_name, envs, Move(paths=paths, planner="worker"))
        except Exception as exc:  # another process moved the robot first
            if "nothing recorded" not in str(exc):
                raise
            continue
        done += 1
        if report:
            print("moved", flush=True)
    store.close()


if __name__ == "__main__":
    main()
