"""The Python module kcrawl against the command line (ctest label python):

  path, run, sweep   the parsed JSON equals `crawl ... --json` parsed (every number to the
                     last bit; the wall times "seconds" and "provenance" aside); the trace and
                     sweep tables give the --trace and --csv files' fields when printed as
                     the CSV prints them (same columns, same order)
  errors             kcrawl.Error carries crawl's message (after "crawl: "), the key at fault
                     and the status, for a bad override, a bad scene text, a missing file, a
                     bad grid; a sweep whose every point failed raises with its result
  leaks              1 000 calls (paths, failing loads, runs with a trace, small sweeps): the
                     resident set grows by less than 4 MB after a warm-up (the C API's
                     own leaks: tests/test_kcrawl.c under ASan)
  threads            2 Python threads (ODE runs, sweeps) give the serial results; the calls
                     release the GIL, so they overlap in time

Usage: CRAWL=build/crawl PYTHONPATH=build/python /usr/bin/python3 tests/python/test_kcrawl.py
[CASE...] (from any directory: the scenes are found from this file)."""

import csv
import io
import json
import math
import os
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

import kcrawl

SRC = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CRAWL = os.environ.get("CRAWL", os.path.join(SRC, "build", "crawl"))
SCENE = "scenes/prototype.cfg"  # relative, as a user types it: "scene" in the JSON
os.chdir(SRC)


def crawl(*args, check=True):
    p = subprocess.run([CRAWL, *args], capture_output=True, text=True)
    if check and p.returncode:
        raise AssertionError("crawl %s: exit %d: %s" % (" ".join(args), p.returncode, p.stderr))
    return p


def strip(doc):
    """doc without the wall times and provenance (they differ from run to run)."""
    if isinstance(doc, dict):
        return {k: strip(v) for k, v in doc.items() if k not in ("seconds", "provenance")}
    if isinstance(doc, list):
        return [strip(v) for v in doc]
    return doc


def same(a, b, what):
    a, b = strip(a), strip(b)
    if a != b:
        for k in sorted(set(a) | set(b)) if isinstance(a, dict) and isinstance(b, dict) else []:
            if a.get(k) != b.get(k):
                raise AssertionError("%s: %s differs: %r != %r" % (what, k, a.get(k), b.get(k)))
        raise AssertionError("%s: %r != %r" % (what, a, b))


def set_args(sets):
    out = []
    for k, v in sets.items():
        out += ["--set", "%s=%s" % (k, v)]
    return out


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


PHASES = ["I", "II", "III", "IV"]


def test_path():
    for sets in ({}, {"segments.0.lambda": 0.72, "path.step": 0.05}, {"analysis": "segment"}):
        want = json.loads(crawl("path", SCENE, "--json", *set_args(sets)).stdout)
        same(kcrawl.path(SCENE, sets=sets), want, "path %s" % sets)
    # the scene from its text: the same document, named as given
    with open(SCENE) as f:
        text = f.read()
    want = json.loads(crawl("path", SCENE, "--json").stdout)
    same(kcrawl.path(kcrawl.Text(text, SCENE)), want, "path from the text")


def test_run():
    sets = {"drive.cycles": 2}
    with tempfile.TemporaryDirectory() as d:
        trace = os.path.join(d, "trace.csv")
        want = json.loads(crawl("run", SCENE, "--json", "--trace", trace, *set_args(sets)).stdout)
        got = kcrawl.run(SCENE, sets=sets, trace=True)
        table = got.pop("trace")
        same(got, want, "run --trace")
        names, rows = read_csv(trace)
    assert list(table.dtype.names) == names, (table.dtype.names, names)
    assert len(table) == len(rows) > 100, (len(table), len(rows))
    for i in range(0, len(rows), 7):  # the table printed as the CSV prints it
        for j, name in enumerate(names):
            v = float(table[i][name])
            text = ("%.6f" % v if name == "t_s" else PHASES[int(v)] if name == "phase"
                    else "%d" % v if name.startswith("contact") else "%.9g" % v)
            assert text == rows[i][j], (i, name, text, rows[i][j])
    # --cycles N is drive.cycles=N; no trace: no table
    want = json.loads(crawl("run", SCENE, "--json", "--cycles", "3").stdout)
    got = kcrawl.run(SCENE, cycles=3)
    assert "trace" not in got
    same(got, want, "run --cycles 3")


def test_sweep():
    grid = {"segments.0.lambda": (0.55, 0.8, 6), "segments.1.lambda": "0.7:0.8:3"}
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "sweep.csv")
        want = json.loads(crawl("sweep", SCENE, "--grid", "segments.0.lambda=0.55:0.8:6",
                                "--grid", "segments.1.lambda=0.7:0.8:3", "--set",
                                "drive.cycles=1", "--json", "--csv", out).stdout)
        got = kcrawl.sweep(SCENE, grid=grid, sets={"drive.cycles": 1})
        names, rows = read_csv(out)
    table, errors = got.pop("rows"), got.pop("errors")
    same(got, want, "sweep")
    assert [n for n in names if n != "error"] == list(table.dtype.names), (names, table.dtype)
    assert len(table) == len(rows) == 18 and len(errors) == 18
    for i, row in enumerate(rows):
        csvrow = dict(zip(names, row))
        assert csvrow["error"] == errors[i], (i, csvrow["error"], errors[i])
        assert csvrow["status"] == ("ok" if table[i]["status"] == 0 else "error")
        for name in table.dtype.names:
            v = float(table[i][name])
            if name.startswith("segments."):
                text, cmp = repr(v), repr(float(csvrow[name]))
            elif name == "status":
                continue
            elif math.isnan(v):
                text, cmp = "", csvrow[name]
            elif name == "class":
                text, cmp = kcrawl.class_name(v), csvrow[name]
            elif name.startswith("n_"):
                text, cmp = "%d" % v, csvrow[name]
            else:
                text, cmp = "%.10g" % v, csvrow[name]
            assert text == cmp, (i, name, text, cmp)
    assert sum(e == "" for e in errors) >= 6, errors  # the sweep has successes and failures


def expect_error(call, key, cli_args, status=None):
    p = crawl(*cli_args, check=False)
    assert p.returncode in (1, 2), p
    try:
        call()
    except kcrawl.Error as e:
        want = p.stderr.strip().splitlines()[-1]
        assert want == "crawl: " + e.message, (want, e.message)
        assert e.key == key, (e.key, key)
        assert (e.status == 9) == (p.returncode == 2), (e.status, p.returncode)
        assert status is None or e.status == status
        return e
    raise AssertionError("no kcrawl.Error for %s" % (cli_args,))


def test_errors():
    expect_error(lambda: kcrawl.path(SCENE, sets={"segments.0.lambda": 0.3}),
                 "segments.0.lambda", ["path", SCENE, "--set", "segments.0.lambda=0.3"])
    expect_error(lambda: kcrawl.run(SCENE, sets={"drive.cycle_time": -1}), "drive.cycle_time",
                 ["run", SCENE, "--set", "drive.cycle_time=-1"])
    expect_error(lambda: kcrawl.run(SCENE, cycles=0), "drive.cycles",
                 ["run", SCENE, "--cycles", "0"])
    expect_error(lambda: kcrawl.path("no/such.cfg"), "", ["path", "no/such.cfg"])
    with tempfile.TemporaryDirectory() as d:  # a syntax error: the same text from the string
        bad = os.path.join(d, "bad.cfg")
        with open(SCENE) as f, open(bad, "w") as g:
            g.write(f.read().replace("pipe = {", "pipe = {{", 1))
        with open(bad) as f:
            text = f.read()
        expect_error(lambda: kcrawl.path(kcrawl.Text(text, bad)), "", ["path", bad])
        e = expect_error(lambda: kcrawl.path(bad), "", ["path", bad])
        assert ":23:" in e.message, e.message
    expect_error(lambda: kcrawl.sweep(SCENE, grid={"segments.0.lambda": "0.6:0.7"}), "",
                 ["sweep", SCENE, "--grid", "segments.0.lambda=0.6:0.7"])
    # every point fails: the sweep fails (crawl exits 1) and the error holds the rows
    try:
        kcrawl.sweep(SCENE, grid={"segments.0.lambda": (0.55, 0.6, 2)})
    except kcrawl.Error as e:
        assert e.message.startswith("all 2 points failed (the first: "), e.message
        assert len(e.result["rows"]) == 2 and all(e.result["errors"]), e.result
    else:
        raise AssertionError("a sweep whose every point failed did not raise")


def rss_kib():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024


def leak_round(i, small):
    """Call i of the leak test: paths, failing loads (an override, a scene text), runs with a
    trace, one-point sweeps."""
    k = i % 20
    try:
        if k < 10:
            kcrawl.path(SCENE)
        elif k < 14:
            kcrawl.path(SCENE, sets={"segments.0.lambda": 0.3})
        elif k < 18:
            kcrawl.path(kcrawl.Text("pipe = {", "<bad>"))
        elif k == 18:
            kcrawl.run(SCENE, sets=small, trace=True)
        else:
            kcrawl.sweep(SCENE, grid={"segments.0.lambda": (0.8, 0.8, 1)}, sets=small)
    except kcrawl.Error:
        pass


def test_leaks():
    small = {"drive.cycles": 1, "engine": "analytic"}
    for i in range(100):  # warm-up: allocator pools, cffi caches
        leak_round(i, small)
    before = rss_kib()
    for i in range(1000):
        leak_round(i, small)
    grown = rss_kib() - before
    assert grown < 4096, "the resident set grew by %d KiB over 1000 calls" % grown
    print("  leaks: 1000 calls (500 paths, 400 failing loads, 50 runs, 50 sweeps): RSS %+d KiB"
          % grown)


def test_threads():
    jobs = [lambda: kcrawl.run(SCENE, sets={"drive.cycles": 2, "segments.0.lambda": 0.72},
                               trace=True),
            lambda: kcrawl.run(SCENE, sets={"drive.cycles": 2}, trace=True),
            lambda: kcrawl.sweep(SCENE, grid={"segments.1.lambda": (0.7, 0.8, 5)},
                                 sets={"drive.cycles": 1}, engine="ode")]
    t0 = time.perf_counter()
    serial = [[job() for job in jobs] for _ in range(2)]
    t_serial = time.perf_counter() - t0
    out = [None, None]

    def worker(k):
        out[k] = [job() for job in jobs]

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(2)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    t_threads = time.perf_counter() - t0
    for k in range(2):
        for a, b in zip(serial[k], out[k]):
            tab_a = a.pop("trace", None)
            tab_b = b.pop("trace", None)
            if tab_a is None:
                tab_a, tab_b = a.pop("rows"), b.pop("rows")
            same(a, b, "thread %d" % k)
            assert tab_a.dtype == tab_b.dtype and len(tab_a) == len(tab_b)
            x = tab_a.view(np.float64)
            y = tab_b.view(np.float64)
            assert np.array_equal(x, y, equal_nan=True), "thread %d: tables differ" % k
    print("  threads: 2 threads %.2f s, serially %.2f s" % (t_threads, t_serial))


CASES = {name[5:]: f for name, f in sorted(globals().items()) if name.startswith("test_")}

if __name__ == "__main__":
    names = sys.argv[1:] or list(CASES)
    failed = 0
    for name in names:
        t0 = time.perf_counter()
        try:
            CASES[name]()
            print("ok   %s (%.2f s)" % (name, time.perf_counter() - t0))
        except Exception as e:  # report every case
            failed += 1
            print("FAIL %s: %s: %s" % (name, type(e).__name__, e))
    print("%d of %d cases failed" % (failed, len(names)) if failed else
          "all %d cases passed" % len(names))
    sys.exit(1 if failed else 0)
