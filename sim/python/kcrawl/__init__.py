"""kresling-crawl from Python: the commands path, run and sweep of `crawl` through the C
library libkcrawl.so (sim/kcrawl/kcrawl.h, cffi in ABI mode: no compiler needed at import).

    import kcrawl
    doc = kcrawl.path("scenes/prototype.cfg", sets={"segments.0.lambda": 0.7})
    run = kcrawl.run("scenes/prototype.cfg", cycles=3, trace=True)
    run["gait_mm"], run["trace"]["head_mm"]          # numpy structured array
    sw = kcrawl.sweep("scenes/prototype.cfg", grid={"segments.0.lambda": (0.55, 0.8, 6)})
    sw["rows"]["gait_ideal_mm"]

Each call returns the JSON document of `crawl COMMAND --json` as Python objects (parsed from
the same text: the same numbers to the last bit), with the time steps (run, trace=True) and the
sweep points as numpy structured arrays whose fields are the columns of --trace and --csv (the
phase 0..3 for I..IV; in a sweep status and class as numbers, class_name() names them, and NaN
for an empty CSV field; the sweep's per-point errors in "errors"). A scene is a file name
(str or os.PathLike) or Text("...libconfig text...", name). sets: {KEY: VALUE} (or a list of
"KEY=VALUE"), applied in order exactly as `--set KEY=VALUE`. Failures raise kcrawl.Error with
the message `crawl` prints after "crawl: ", the scene key at fault and the status.
Units: lengths mm, angles rad, forces N, times s, masses g. The calls release the GIL: threads
run in parallel (the library's handles are per call)."""

import json as _json
import os as _os
import re as _re

import numpy as _np
from cffi import FFI as _FFI

from . import _paths

__all__ = ["Error", "Text", "path", "run", "sweep", "class_name", "version"]


def _declarations(header):
    """The C declarations of kcrawl.h for cffi: without comments and preprocessor lines but
    the integer constants, without the extern "C" lines."""
    text = _re.sub(r"/\*.*?\*/", "", header, flags=_re.S)
    keep = []
    for line in text.splitlines():
        m = _re.match(r"\s*#\s*define\s+(KCRAWL_[A-Z_]+)\s+(\d+)u?\s*$", line)
        if m:
            keep.append("#define %s %s" % m.groups())
        elif not line.lstrip().startswith("#") and line.strip() not in ('extern "C" {', "}"):
            keep.append(line)
    return "\n".join(keep)


_here = _os.path.dirname(_os.path.abspath(__file__))
_ffi = _FFI()
with open(_os.path.join(_here, "kcrawl.h"), encoding="utf-8") as _f:
    _ffi.cdef(_declarations(_f.read()))
_lib = _ffi.dlopen(_paths.LIBRARY)


class Error(Exception):
    """A failed call: message (as `crawl` prints it after "crawl: "), key (the scene key at
    fault, "" when none), status (the library's status code, strerror its text); result: the
    sweep's data when every point failed (else None)."""

    def __init__(self, message, key="", status=0, result=None):
        super().__init__(message)
        self.message, self.key, self.status, self.result = message, key, status, result
        self.strerror = _ffi.string(_lib.kcrawl_strerror(status)).decode() if status else ""


class Text:
    """A scene given as its libconfig text; name stands for the file in messages."""

    def __init__(self, text, name="<string>"):
        self.text, self.name = text, name


def version():
    """The library's version (as `crawl --version` and <kcrawl/version.h>)."""
    return _ffi.string(_lib.kcrawl_version()).decode()


def class_name(code):
    """The cycle class of a sweep row's class code ("valid", ...)."""
    return _ffi.string(_lib.kcrawl_cycle_class_name(int(code))).decode()


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)  # the shortest text that reads back to v
    return str(v)


def _sets(sets):
    if sets is None:
        return []
    if isinstance(sets, dict):
        return ["%s=%s" % (k, _value(v)) for k, v in sets.items()]
    return [s if isinstance(s, str) else "%s=%s" % (s[0], _value(s[1])) for s in sets]


def _cstrings(items):
    """A char *[] of the strings and the buffers that keep them alive."""
    bufs = [_ffi.new("char[]", s.encode()) for s in items]
    return _ffi.new("char *[]", bufs) if bufs else _ffi.NULL, bufs


def _raise(err, result=None):
    raise Error(_ffi.string(err.message).decode(errors="replace"),
                _ffi.string(err.key).decode(errors="replace"), err.status, result)


class _Scene:
    """A loaded scene (kcrawl_scene), freed on exit."""

    def __init__(self, scene, sets):
        items = _sets(sets)
        arr, keep = _cstrings(items)
        err = _ffi.new("kcrawl_error *")
        if isinstance(scene, Text):
            p = _lib.kcrawl_scene_string(scene.text.encode(), scene.name.encode(), arr,
                                         len(items), err)
        else:
            p = _lib.kcrawl_scene_file(_os.fsencode(scene), arr, len(items), err)
        del keep
        if p == _ffi.NULL:
            _raise(err)
        self.p = p

    def __enter__(self):
        return self.p

    def __exit__(self, *exc):
        _lib.kcrawl_scene_free(self.p)


def _table(res):
    """The result's table as a numpy structured array (a copy), or None."""
    t = _lib.kcrawl_result_table(res)
    if t.n_cols == 0:
        return None
    names = [_ffi.string(t.names[j]).decode() for j in range(t.n_cols)]
    flat = _np.frombuffer(_ffi.buffer(t.data, t.n_rows * t.n_cols * 8), dtype=_np.float64)
    dtype = _np.dtype([(n, _np.float64) for n in names])
    return flat.copy().view(dtype)


def _document(res, err, st, table_key=None, errors=False):
    """The parsed JSON document (+ the table, + the rows' errors) of res, which is freed."""
    if res[0] == _ffi.NULL:
        _raise(err)
    try:
        doc = _json.loads(_ffi.string(_lib.kcrawl_result_json(res[0])).decode())
        if table_key:
            doc[table_key] = _table(res[0])
        if errors:
            doc["errors"] = [_ffi.string(_lib.kcrawl_result_row_error(res[0], i)).decode()
                             for i in range(len(doc[table_key]))]
    finally:
        _lib.kcrawl_result_free(res[0])
    if st:
        _raise(err, doc)
    return doc


def path(scene, sets=None):
    """`crawl path SCENE --json`: the equilibrium paths, jumps and (two segments) the cycle."""
    with _Scene(scene, sets) as sc:
        res, err = _ffi.new("kcrawl_result **"), _ffi.new("kcrawl_error *")
        st = _lib.kcrawl_path(sc, res, err)
        return _document(res, err, st)


def run(scene, sets=None, cycles=None, trace=False):
    """`crawl run SCENE [--cycles N] --json`; trace=True adds "trace": every time step (the
    columns of --trace)."""
    items = _sets(sets) + ([] if cycles is None else ["drive.cycles=%s" % _value(cycles)])
    with _Scene(scene, items) as sc:
        res, err = _ffi.new("kcrawl_result **"), _ffi.new("kcrawl_error *")
        st = _lib.kcrawl_run(sc, _lib.KCRAWL_TRACE if trace else 0, res, err)
        return _document(res, err, st, "trace" if trace else None)


def _grid(key, spec):
    if isinstance(spec, str):
        return "%s=%s" % (key, spec)
    start, stop, count = spec
    return "%s=%s:%s:%d" % (key, _value(start), _value(stop), count)


def sweep(scene, grid, sets=None, engine="analytic"):
    """`crawl sweep SCENE --grid KEY=START:STOP:COUNT... --json`: grid {KEY: (START, STOP,
    COUNT)} or {KEY: "START:STOP:COUNT"}, the first key varying slowest; adds "rows" (the
    points, the columns of --csv but error) and "errors" (per point, "" when it ran)."""
    specs = [_grid(k, v) for k, v in grid.items()]
    with _Scene(scene, sets) as sc:
        garr, keep = _cstrings(specs)
        res, err = _ffi.new("kcrawl_result **"), _ffi.new("kcrawl_error *")
        st = _lib.kcrawl_sweep(sc, garr, len(specs), engine.encode(), res, err)
        del keep
        return _document(res, err, st, "rows", errors=True)
