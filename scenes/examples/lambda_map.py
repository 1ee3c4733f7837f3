#!/usr/bin/python3
"""The lambda map of the paper's figure 6d through the Python module kcrawl: the ideal gait
(mm per cycle) of the prototype over the grid of both segments' lambda, as

    crawl sweep scenes/prototype.cfg --grid segments.0.lambda=0.5:1:51 \\
                                     --grid segments.1.lambda=0.5:1:51 --csv FILE

computes it, timed beside that command (the median of --repeat paired runs, default 3 on the
coarse grid and 1 on the fine one (about 25 s a run here): the module's call, then the
command's whole process, each on the machine's OpenMP threads).

    PYTHONPATH=build/python /usr/bin/python3 scenes/examples/lambda_map.py [--coarse]
        [--check] [--repeat N] [--scene FILE]

--coarse: a 5 x 6 grid (lambda_I 0.6 .. 1, lambda_II 0.55 .. 0.8) instead of 51 x 51;
--check: also compare every point with the command's CSV (exit 1 when one differs). Points
without a valid actuation cycle (figure 6e) are shown as "." (failed) and their class is
counted. The command is CRAWL (environment), else build/crawl of this source tree."""

import argparse
import csv
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import kcrawl

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CRAWL = os.environ.get("CRAWL", os.path.join(ROOT, "build", "crawl"))


def grids(coarse):
    if coarse:
        return {"segments.0.lambda": (0.6, 1.0, 5), "segments.1.lambda": (0.55, 0.8, 6)}
    return {"segments.0.lambda": (0.5, 1.0, 51), "segments.1.lambda": (0.5, 1.0, 51)}


def cli_sweep(scene, grid, out):
    args = [CRAWL, "sweep", scene, "--csv", out]
    for key, (start, stop, count) in grid.items():
        args += ["--grid", "%s=%r:%r:%d" % (key, start, stop, count)]
    t0 = time.perf_counter()
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def show(rows, grid):
    """The map: lambda_I down, lambda_II across; the gait in mm, "." without a valid run."""
    (k0, (a0, b0, n0)), (k1, (a1, b1, n1)) = grid.items()
    gait = rows["gait_ideal_mm"].reshape(n0, n1)
    x0 = rows[k0].reshape(n0, n1)[:, 0]
    x1 = rows[k1].reshape(n0, n1)[0, :]
    step = 1 if n1 <= 11 else 5  # the fine map: every 5th column and row
    print("ideal gait (mm per cycle); rows %s, columns %s" % (k0, k1))
    print("        " + "".join("%7.2f" % v for v in x1[::step]))
    for i in range(0, n0, step):
        cells = ("%7.1f" % g if math.isfinite(g) else "      ." for g in gait[i, ::step])
        print("%7.2f " % x0[i] + "".join(cells))


def check(rows, errors, out):
    """Every point as the command's CSV has it (the CSV's %.10g numbers, its class names)."""
    with open(out, newline="") as f:
        want = list(csv.DictReader(f))
    bad = 0
    for i, w in enumerate(want):
        g = rows[i]["gait_ideal_mm"]
        got = "%.10g" % g if math.isfinite(g) else ""
        cls = kcrawl.class_name(rows[i]["class"]) if math.isfinite(rows[i]["class"]) else ""
        if got != w["gait_ideal_mm"] or cls != w["class"] or errors[i] != w["error"]:
            bad += 1
            if bad <= 5:
                print("differs at row %d: %s %s against %s %s" % (i, got, cls, w["gait_ideal_mm"],
                                                                 w["class"]))
    return bad, len(want)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--coarse", action="store_true")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--repeat", type=int, default=None, help="pairs timed (3, fine map 1)")
    ap.add_argument("--scene", default=os.path.join("scenes", "prototype.cfg"))
    a = ap.parse_args()
    os.chdir(ROOT)
    grid = grids(a.coarse)
    t_mod, t_cli = [], []
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "sweep.csv")
        repeat = a.repeat if a.repeat else 3 if a.coarse else 1
        for _ in range(max(1, repeat)):
            t0 = time.perf_counter()
            sw = kcrawl.sweep(a.scene, grid=grid)
            t_mod.append(time.perf_counter() - t0)
            t_cli.append(cli_sweep(a.scene, grid, out))
        rows, errors = sw["rows"], sw["errors"]
        show(rows, grid)
        valid = sum(1 for e in errors if not e)
        print("%d points, %d with a valid run" % (len(rows), valid))
        print("time (median of %d): kcrawl.sweep %.3f s, crawl sweep %.3f s (whole process, "
              "CSV written); ratio %.2f" % (len(t_mod), statistics.median(t_mod),
                                            statistics.median(t_cli),
                                            statistics.median(t_mod) / statistics.median(t_cli)))
        if a.check:
            bad, n = check(rows, errors, out)
            print("check: %d of %d points as crawl sweep's CSV" % (n - bad, n))
            if bad or n != len(rows) or valid == 0:
                return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
