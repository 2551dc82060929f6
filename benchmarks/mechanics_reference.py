"""crplan's Cosserat-rod model against tdcr-modeling's (Rao, Peyron, Lilge,
Burgner-Kahrs, Frontiers in Robotics and AI 2021), the field's reference implementation,
on its example robot (SPEC §11; ``--robot tdcr-example``). A benchmark, not a test: the
project's tests do not need the reference.

    python benchmarks/mechanics_reference.py [--reference /tmp/tdcr/cosserat_bench]
        [--json results/mechanics_reference.json]

The reference is built outside the project from a fetched copy of
github.com/SvenLilge/tdcr-modeling (its ``c++/src/cosseratrodmodel.cpp``, Eigen and GSL)
with a small driver that reads cases on stdin (the one below, written to the build
folder by ``--write-driver``): each case's tip (mm), whether its solver says it
succeeded (its own test: least-squares residual <= 1e-6), and its time. Without a built
reference, only the published case (tip (127.6, 143.5, 336.4) mm) is compared.

Both solve every case from the straight rod (the reference's default, no
continuation); crplan's time with continuation (the same case again from its own last
solution) is reported beside. Tendon forces in N; tip force in N and tip moment in N m
(the reference's units) in the base frame.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

#: (tendon forces N x 6, tip force N, tip moment N m): the published case first.
CASES: list[tuple[list[float], list[float], list[float]]] = [
    ([4, 0, 0, 0, 2, 0], [0, 0, 0], [0, 0, 0]),
    ([2, 0, 0, 0, 0, 0], [0, 0, 0], [0, 0, 0]),
    ([0, 3, 0, 0, 0, 0], [0, 0, 0], [0, 0, 0]),
    ([0, 0, 0, 0, 0, 3], [0, 0, 0], [0, 0, 0]),
    ([1, 2, 0, 0, 0, 1.5], [0, 0, 0], [0, 0, 0]),
    ([5, 0, 0, 5, 0, 0], [0, 0, 0], [0, 0, 0]),
    ([3, 3, 3, 0, 0, 0], [0, 0, 0], [0, 0, 0]),
    ([6, 0, 0, 0, 4, 0], [0, 0, 0], [0, 0, 0]),
    ([8, 0, 0, 0, 0, 0], [0, 0, 0], [0, 0, 0]),
    ([0, 0, 0, 10, 0, 0], [0, 0, 0], [0, 0, 0]),
    ([4, 0, 0, 0, 2, 0], [0, 0, -0.5], [0, 0, 0]),  # beyond buckling (see BUCKLING_N)
    ([4, 0, 0, 0, 2, 0], [0, 0, 0.5], [0, 0, 0]),
    ([2, 0, 0, 0, 0, 0], [0.1, 0, 0], [0, 0, 0]),
    ([0, 0, 0, 0, 0, 0], [0, 0.05, 0], [0, 0, 0]),
    ([1, 0, 0, 1, 0, 0], [0, 0, -1], [0, 0, 0]),  # beyond buckling
    ([4, 0, 0, 0, 2, 0], [0, 0, -0.1], [0, 0, 0]),
    ([3, 0, 0, 0, 2, 1], [0.05, -0.05, 0], [0, 0.005, 0]),
    ([0, 0, 0, 0, 0, 0], [0, 0, 0], [0.01, 0, 0]),
    ([2, 1, 0, 0, 3, 0], [-0.1, 0.1, -0.2], [0, 0, 0.002]),
]
PUBLISHED_TIP_MM = (127.6, 143.5, 336.4)
#: Euler's load of the straight example robot as a cantilever, pi^2 E I / (4 L^2) (N):
#: beyond it a compressive tip force has several equilibria (the straight-ish one both
#: solvers find from the straight rod is unstable; load steps find a buckled one).
BUCKLING_N = math.pi ** 2 * 54e3 * math.pi * 0.7 ** 4 / 4 / (4 * 400.0 ** 2)

DRIVER = r'''// crplan's driver for tdcr-modeling's Cosserat-rod model: one case per stdin line
// "t1 t2 t3 t4 t5 t6 fx fy fz lx ly lz" (N, N m, base frame); prints per case
// "ok|failed x y z seconds residual" (tip in mm).
#include "cosseratrodmodel.h"
#include <chrono>
#include <iostream>
#include <Eigen/Dense>
int main() {
    CosseratRodModel model;
    std::array<double,2> length{0.2, 0.2};
    std::array<int,2> disks{10, 10};
    std::array<double,2> pr{10e-3, 10e-3};
    std::vector<Eigen::Vector3d> routing;
    for (int k = 0; k < 2; k++) {
        Eigen::Vector3d t1(0, pr[k], 0), t2(pr[k]*std::cos(-M_PI/6), pr[k]*std::sin(-M_PI/6), 0),
            t3(pr[k]*std::cos(7*M_PI/6), pr[k]*std::sin(7*M_PI/6), 0);
        routing.push_back(t1); routing.push_back(t2); routing.push_back(t3);
    }
    model.setRobotParameters(length, 54e9, routing, disks, pr, 0.7e-3);
    Eigen::MatrixXd q(6,1);
    Eigen::Vector3d f, l;
    while (true) {
        for (int i = 0; i < 6; i++) if (!(std::cin >> q(i,0))) return 0;
        for (int i = 0; i < 3; i++) std::cin >> f(i);
        for (int i = 0; i < 3; i++) std::cin >> l(i);
        Eigen::MatrixXd frames;
        auto t0 = std::chrono::steady_clock::now();
        bool ok = model.forwardKinematics(frames, q, f, l);
        double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        int c = frames.cols();
        std::cout << (ok ? "ok" : "failed") << " " << 1e3*frames(0,c-1) << " "
                  << 1e3*frames(1,c-1) << " " << 1e3*frames(2,c-1) << " " << s << " "
                  << model.getFinalResudial() << std::endl;
    }
}
'''
BUILD = ("g++ -O2 -I include -I /usr/include/eigen3 bench_main.cpp src/cosseratrodmodel.cpp "
         "-o ../cosserat_bench -lgsl -lgslcblas -lm   (in the fetched copy's c++ folder)")


def run_reference(binary: Path) -> list[dict]:
    """Every case through the reference's driver."""
    text = "\n".join(" ".join(str(x) for x in (*t, *f, *m)) for t, f, m in CASES) + "\n"
    out = subprocess.run([str(binary)], input=text, capture_output=True, text=True,
                         check=True, timeout=1800).stdout.split("\n")
    rows = []
    for line in out:
        if line.strip():
            status, x, y, z, seconds, residual = line.split()
            rows.append({"ok": status == "ok", "tip_mm": [float(x), float(y), float(z)],
                         "seconds": float(seconds), "residual": float(residual)})
    return rows


def _by_load_steps(robot, tau, force, moment) -> list[float]:  # noqa: ANN001
    """The tip reached by stepping the loads up in twentieths, each solve continuing
    from the last: the equilibrium connected to the straight rod."""
    from crplan.mechanics.cosserat import CosseratModel
    from crplan.mechanics.model import Loads

    model = CosseratModel(robot)
    for k in range(1, 21):
        sol = model.solve(Loads.of(robot, np.multiply(tau, k / 20), np.multiply(force, k / 20),
                                   np.multiply(moment, 1e3 * k / 20)))
    return sol.tip_mm.tolist() if sol.converged else []


def run_crplan(repeats: int) -> list[dict]:
    """Every case through crplan's Cosserat-rod model, from the straight rod, and again
    continuing from its own solution."""
    from crplan.mechanics.cosserat import STRAIGHT, CosseratModel
    from crplan.mechanics.model import Loads
    from crplan.mechanics.robot import load_robot

    robot = load_robot("tdcr-example")
    model = CosseratModel(robot)
    model.solve(Loads.of(robot, [1, 0, 0, 0, 0, 0]))  # compiled (or loaded) before timing
    rows = []
    for tau, force, moment in CASES:
        loads = Loads.of(robot, tau, force, np.asarray(moment) * 1e3)  # N m -> N mm
        cold = []
        for _ in range(repeats):
            model._guess = STRAIGHT.copy()
            start = time.perf_counter()
            sol = model.solve(loads)
            cold.append(time.perf_counter() - start)
        warm = []
        for _ in range(repeats):
            start = time.perf_counter()
            model.solve(loads)
            warm.append(time.perf_counter() - start)
        rows.append({"converged": sol.converged, "residual": sol.residual,
                     "tip_mm": sol.tip_mm.tolist(), "iterations": sol.iterations,
                     "seconds": float(np.median(cold)),
                     "seconds_continued": float(np.median(warm)),
                     "tip_by_load_steps_mm": _by_load_steps(robot, tau, force, moment),
                     "tip_without_kinks_mm": CosseratModel(robot, tendon_kinks=False)
                     .solve(loads).tip_mm.tolist()})
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reference", default="/tmp/tdcr/cosserat_bench",
                    help="the built driver (see --write-driver)")
    ap.add_argument("--write-driver", metavar="FOLDER",
                    help="write the driver's source (bench_main.cpp) into the fetched copy's "
                    "c++ folder and say how to build it, then stop")
    ap.add_argument("--repeats", type=int, default=5, help="crplan's timing repeats (median)")
    ap.add_argument("--json", help="write the rows here")
    args = ap.parse_args()
    if args.write_driver:
        Path(args.write_driver, "bench_main.cpp").write_text(DRIVER)
        print(f"wrote {Path(args.write_driver, 'bench_main.cpp')}; build: {BUILD}")
        return 0
    ours = run_crplan(args.repeats)
    binary = Path(args.reference)
    ref = run_reference(binary) if binary.is_file() else None
    if ref is None:
        print(f"no reference at {binary}: the published case only", file=sys.stderr)
    print(f"{'case':>4} {'tendons N':<22} {'tip force N':<18} {'tip moment N m':<18} "
          f"{'crplan tip mm':<26} {'reference tip mm':<26} {'dist mm':>8} {'ref ok':>6} "
          f"{'crplan ms':>9} {'cont. ms':>8} {'ref ms':>8}"
          + f" {'no-kink mm':>9}")
    rows = []
    for k, ((tau, force, moment), o) in enumerate(zip(CASES, ours)):
        r = ref[k] if ref else ({"ok": True, "tip_mm": list(PUBLISHED_TIP_MM), "seconds": None}
                                if k == 0 else None)
        dist = None if r is None else float(np.linalg.norm(np.subtract(o["tip_mm"], r["tip_mm"])))
        no_kink = (None if r is None else
                   float(np.linalg.norm(np.subtract(o["tip_without_kinks_mm"], r["tip_mm"]))))
        rows.append({"case": k + 1, "tendon_forces_n": tau, "tip_force_n": force,
                     "tip_moment_nm": moment, "beyond_buckling": -force[2] > BUCKLING_N,
                     "crplan": o, "reference": r, "distance_mm": dist,
                     "distance_without_kinks_mm": no_kink})
        fmt = lambda v: "(" + ", ".join(f"{x:.2f}" for x in v) + ")"  # noqa: E731
        print(f"{k + 1:>4} {str(tau):<22} {str(force):<18} {str(moment):<18} "
              f"{fmt(o['tip_mm']) + ('' if o['converged'] else ' NC'):<26} "
              f"{fmt(r['tip_mm']) if r else '-':<26} "
              f"{'-' if dist is None else f'{dist:.4f}':>8} "
              f"{('yes' if r['ok'] else 'NO') if r else '-':>6} "
              f"{o['seconds'] * 1e3:>9.2f} {o['seconds_continued'] * 1e3:>8.2f} "
              f"{r['seconds'] * 1e3 if r and r['seconds'] else float('nan'):>8.1f}"
              + (f" {no_kink:>9.4f}" if no_kink is not None else ""))
    for x in rows:
        steps = x["crplan"]["tip_by_load_steps_mm"]
        x["crplan"]["load_steps_distance_mm"] = (
            float(np.linalg.norm(np.subtract(steps, x["crplan"]["tip_mm"]))) if steps else None)
    compared = [x for x in rows if x["distance_mm"] is not None]
    both_ok = [x for x in compared if x["reference"]["ok"] and x["crplan"]["converged"]]
    summary = {
        "cases": len(rows),
        "reference_failed": sum(1 for x in compared if not x["reference"]["ok"]),
        "crplan_not_converged": sum(1 for x in rows if not x["crplan"]["converged"]),
        "max_distance_mm_where_both_converged": max((x["distance_mm"] for x in both_ok),
                                                    default=None),
        "crplan_max_distance_to_load_steps_mm": max(
            (x["crplan"]["load_steps_distance_mm"] or 0.0) for x in rows),
        "max_distance_without_kinks_mm_where_both_converged": max(
            (x["distance_without_kinks_mm"] for x in both_ok), default=None),
        "buckling_load_n": BUCKLING_N,
        "within_1_mm": sum(1 for x in both_ok if x["distance_mm"] <= 1.0),
        "crplan_median_ms": 1e3 * float(np.median([x["crplan"]["seconds"] for x in rows])),
        "crplan_continued_median_ms": 1e3 * float(np.median(
            [x["crplan"]["seconds_continued"] for x in rows])),
        "reference_median_ms": (1e3 * float(np.median([x["reference"]["seconds"]
                                                       for x in compared]))
                                if ref else None),
    }
    print(json.dumps(summary, indent=1))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"summary": summary, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
