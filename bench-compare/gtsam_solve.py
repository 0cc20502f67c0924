#!/usr/bin/env python3
"""Times GTSAM's Levenberg-Marquardt (its default parameters) on a g2o file.

    python3 bench-compare/gtsam_solve.py FILE.g2o OUT.g2o [--runs N] [--init file|chordal]

Prints one JSON line: parse_ms, init_ms, median solve_ms over N runs, the
iterations, and GTSAM's own final error; writes the solution's VERTEX lines to OUT.g2o
so that bench-compare scores it with g2o's chi2 (GTSAM's Pose3 error is the
log map, another objective on SE(3) files; on SE(2) files it is g2o's).

The first vertex is held by a prior of standard deviation 1e-6 at its start
value (g2o and graphopt fix it instead). `--init chordal` starts from GTSAM's own
initialization: InitializePose3 (chordal, then one Gauss-Newton pass) on SE(3)
files, LAGO on SE(2) files. Install: `pip install gtsam` (4.3.0 was measured).
"""

import json
import statistics
import sys
import time

import gtsam
import numpy as np


def write_vertices(values, keys, is3d: bool, out: str) -> None:
    # gtsam.writeG2o prints 6 significant digits; the score needs all of them.
    with open(out, "w") as f:
        for k in keys:
            if is3d:
                p = values.atPose3(k)
                t, q = p.translation(), p.rotation().toQuaternion()
                f.write(
                    f"VERTEX_SE3:QUAT {k} {float(t[0])!r} {float(t[1])!r} {float(t[2])!r} "
                    f"{q.x()!r} {q.y()!r} {q.z()!r} {q.w()!r}\n"
                )
            else:
                p = values.atPose2(k)
                f.write(f"VERTEX_SE2 {k} {p.x()!r} {p.y()!r} {p.theta()!r}\n")


def main() -> None:
    args = sys.argv[1:]
    runs, init = 5, "file"
    if "--runs" in args:
        k = args.index("--runs")
        runs = int(args[k + 1])
        del args[k : k + 2]
    if "--init" in args:
        k = args.index("--init")
        init = args[k + 1]
        del args[k : k + 2]
    path, out = args
    with open(path) as f:
        is3d = any(line.startswith(("VERTEX_SE3", "EDGE_SE3")) for line in f)
    start = time.perf_counter()
    graph, initial = gtsam.readG2o(path, is3d)
    parse_ms = (time.perf_counter() - start) * 1e3
    keys = sorted(initial.keys())
    first = keys[0]
    if is3d:
        prior = gtsam.PriorFactorPose3(
            first, initial.atPose3(first), gtsam.noiseModel.Isotropic.Sigma(6, 1e-6)
        )
    else:
        prior = gtsam.PriorFactorPose2(
            first, initial.atPose2(first), gtsam.noiseModel.Isotropic.Sigma(3, 1e-6)
        )
    with_prior = gtsam.NonlinearFactorGraph(graph)
    with_prior.add(prior)
    init_ms = 0.0
    if init == "chordal":
        start = time.perf_counter()
        if is3d:
            initial = gtsam.InitializePose3.initialize(with_prior)
        else:
            initial = gtsam.lago.initialize(with_prior)
        init_ms = (time.perf_counter() - start) * 1e3
    times, result, iterations = [], None, 0
    for _ in range(runs):
        params = gtsam.LevenbergMarquardtParams()
        start = time.perf_counter()
        optimizer = gtsam.LevenbergMarquardtOptimizer(with_prior, initial, params)
        result = optimizer.optimize()
        times.append((time.perf_counter() - start) * 1e3)
        iterations = optimizer.iterations()
    write_vertices(result, keys, is3d, out)
    print(
        json.dumps(
            {
                "parse_ms": parse_ms,
                "init_ms": init_ms,
                "solve_ms": statistics.median(times),
                "iterations": iterations,
                "gtsam_error": with_prior.error(result),
                "numpy": np.__version__,
            }
        )
    )


if __name__ == "__main__":
    main()
