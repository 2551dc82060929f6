"""A child process that executes random plans against a wear store (for crash and
concurrency tests).

Usage: ``python worker.py DB ROBOT N SEED [--report] [--hold-at K S]`` (``N < 0``:
forever).

``--report`` prints ``moved`` on stdout after each committed move, so that a parent can
follow the child's progress instead of guessing it from the time. ``--hold-at K S``
stops the child inside its move K (counted from 0; one step per section, so always the
same SQL statements): just before the S-th SQL statement the store's connection runs
for it (counted from 1), the child prints ``holding`` and waits there for a signal. If
the move needs fewer statements, the child prints ``moved`` and ``complete`` after it
and waits then. A parent kills it where it waits.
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
    hold_at, hold_statement = -1, 0
    if "--hold-at" in options:
        i = options.index("--hold-at")
        hold_at, hold_statement = int(options[i + 1]), int(options[i + 2])
    statements = [-1]  # statements of the held move so far; -1: not in it

    def wait_for_a_signal(line: str) -> None:
        print(line, flush=True)
        while True:  # until the parent's SIGKILL
            signal.pause()

    def on_statement(sql: str) -> None:
        if statements[0] >= 0:
            statements[0] += 1
            if statements[0] == hold_statement:
                wait_for_a_signal("holding")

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
        held = done == hold_at
        for env, start in zip(envs, pose):
            path = [int(start)]
            for _ in range(1 if held else int(rng.integers(1, 6))):
                nb = env.neighbours(path[-1])
                path.append(int(nb[rng.integers(len(nb))]))
            paths.append(path)
        statements[0] = 0 if held else -1
        try:
            store.execute(robot_name, envs, Move(paths=paths, planner="worker"))
        except Exception as exc:  # another process moved the robot first
            if "nothing recorded" not in str(exc):
                raise
            continue
        finally:
            statements[0] = -1
        done += 1
        if report:
            print("moved", flush=True)
        if held:
            wait_for_a_signal("complete")
    store.close()


if __name__ == "__main__":
    main()
