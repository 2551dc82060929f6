"""A child process that executes random plans against a wear store (for crash and
concurrency tests). Usage: python worker.py DB ROBOT N SEED  (N < 0: forever)."""

import sys

import numpy as np

from crplan.robot import Robot
from crplan.wear.store import Move, WearStore


def main() -> None:
    db, robot_name, n, seed = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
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
        try:
            store.execute(robot_name, envs, Move(paths=paths, planner="worker"))
        except Exception as exc:  # another process moved the robot first
            if "nothing recorded" not in str(exc):
                raise
            continue
        done += 1
    store.close()


if __name__ == "__main__":
    main()
