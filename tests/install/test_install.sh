#!/usr/bin/env bash
# The installed tree (README "Use from other programs"): `cmake --install BUILD --prefix P`
# into a temporary prefix, then two programs built against P alone, one through pkg-config
# and cc, one through CMake's find_package(kcrawl CONFIG), give the JSON of `crawl run
# --json` (the numbers; timings and provenance aside) for a scene read from its file and
# from a string, and the same error text and exit status; the header compiles as C++ with C
# linkage; the prefix moved elsewhere still builds and runs (the package files name paths
# relative to themselves), and the installed Python module imports from the prefix and runs.
# Usage: tests/install/test_install.sh BUILD_DIR
set -euo pipefail
export LC_ALL=C
build=$(cd "${1:?usage: test_install.sh BUILD_DIR}" && pwd)
cd "$(dirname "$0")/../.."
src=$PWD
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
fail=0
bad() { echo "FAIL: $*"; fail=1; }
# the JSON's numbers: the wall times (seconds) and provenance dropped, keys sorted
norm() { jq -S 'walk(if type == "object" then del(.seconds, .provenance) else . end)'; }

cmake --install "$build" --prefix "$t/p" >"$t/install.log"
for f in include/kcrawl/kcrawl.h include/kcrawl/version.h bin/crawl; do
    [ -e "$t/p/$f" ] || bad "not installed: $f"
done
pc=$(find "$t/p" -name kcrawl.pc) && [ -n "$pc" ] || { bad "no kcrawl.pc"; exit 1; }
[ -n "$(find "$t/p" -name kcrawlConfig.cmake)" ] || bad "no kcrawlConfig.cmake"
[ -n "$(find "$t/p" -name 'libkcrawl.so.*')" ] || bad "no libkcrawl.so.*"
grep -rq -- "$build" "$t/p/include" "$pc" && bad "the installed headers or kcrawl.pc name the build tree"
# the header from C++ (extern "C"; build-essential has g++)
if command -v c++ >/dev/null; then
    printf '#include <kcrawl/kcrawl.h>\nint main() { kcrawl_error e; return kcrawl_scene_file("x", nullptr, 0, &e) ? 0 : e.status; }\n' >"$t/cxx.cc"
    c++ -std=c++11 -Wall -Wextra -pedantic -Werror -I"$t/p/include" -c "$t/cxx.cc" -o "$t/cxx.o" ||
        bad "<kcrawl/kcrawl.h> does not compile as C++"
    nm "$t/cxx.o" | grep -q ' U kcrawl_scene_file$' || bad "C++ does not see kcrawl_scene_file as a C function"
fi

scene=scenes/prototype.cfg
sets=(drive.cycles=2 segments.1.lambda=0.76)
crawl_args=()
for s in "${sets[@]}"; do crawl_args+=(--set "$s"); done
"$t/p/bin/crawl" run "$scene" --json "${crawl_args[@]}" | norm >"$t/want.json"
[ -s "$t/want.json" ] || bad "the installed crawl gives no JSON"
# the installed crawl finds its plot module (LIBDIR/kcrawl) and crawl-mpi (beside it)
[ -x "$t/p/bin/crawl-mpi" ] || bad "not installed: bin/crawl-mpi"
"$t/p/bin/crawl" path "$scene" --plot "$t/path.png" >/dev/null && [ -s "$t/path.png" ] ||
    bad "the installed crawl cannot plot (its plot module)"

# (1) pkg-config and cc, against the moved prefix too
build_pc() { # build_pc PREFIX OUT
    local pcdir libdir
    pcdir=$(dirname "$(find "$1" -name kcrawl.pc)")
    libdir=$(PKG_CONFIG_PATH=$pcdir pkg-config --variable=libdir kcrawl)
    # shellcheck disable=SC2046
    cc -std=c11 -Wall -Wextra -pedantic -Werror -o "$2" tests/install/consumer.c \
        $(PKG_CONFIG_PATH=$pcdir pkg-config --cflags --libs kcrawl) -Wl,-rpath,"$libdir"
}
check_consumer() { # check_consumer WHAT BINARY
    local mode
    for mode in file string; do
        if ! "$2" "$mode" "$scene" "${sets[@]}" | norm >"$t/got.json"; then
            bad "$1 ($mode): failed"
        elif ! diff -u "$t/want.json" "$t/got.json" >"$t/diff"; then
            bad "$1 ($mode): its JSON differs from crawl run --json:"
            head -20 "$t/diff"
        fi
    done
    local want_rc=0 got_rc=0
    "$t/p/bin/crawl" run "$scene" --set segments.0.lambda=0.3 2>"$t/want.err" >/dev/null || want_rc=$?
    "$2" file "$scene" segments.0.lambda=0.3 2>"$t/got.err" >/dev/null || got_rc=$?
    [ "$want_rc" = "$got_rc" ] || bad "$1: exit $got_rc on a bad --set, crawl: $want_rc"
    cmp -s "$t/want.err" "$t/got.err" || bad "$1: error text $(cat "$t/got.err"), crawl: $(cat "$t/want.err")"
}
build_pc "$t/p" "$t/consumer_pc" && check_consumer "pkg-config consumer" "$t/consumer_pc" ||
    bad "the pkg-config consumer does not build"

# (2) CMake's find_package
if cmake -S tests/install -B "$t/cm" -DCMAKE_PREFIX_PATH="$t/p" >"$t/cm.log" 2>&1 &&
    cmake --build "$t/cm" >>"$t/cm.log" 2>&1; then
    check_consumer "CMake consumer" "$t/cm/consumer"
else
    bad "the CMake consumer does not build:"
    tail -20 "$t/cm.log"
fi

# (3) the prefix moved: pkg-config's paths and the Python module follow
mv "$t/p" "$t/moved"
if build_pc "$t/moved" "$t/consumer_moved"; then
    "$t/consumer_moved" file "$scene" "${sets[@]}" | norm | cmp -s - "$t/want.json" ||
        bad "the consumer built against the moved prefix differs"
else
    bad "the moved prefix does not build through pkg-config"
fi
py=$(find "$t/moved" -type d -name kcrawl -path '*python3*')
if [ -z "$py" ]; then
    bad "no Python module installed"
else
    PYTHONPATH=$(dirname "$py") /usr/bin/python3 - "$t/moved" "$scene" <<'PY' || bad "the installed Python module"
import sys, kcrawl
assert kcrawl.__file__.startswith(sys.argv[1]), kcrawl.__file__
doc = kcrawl.path(sys.argv[2])
assert doc["cycle"]["class"] == "valid", doc["cycle"]
print("installed module: %s, version %s" % (kcrawl.__file__, kcrawl.version()))
PY
fi
[ $fail = 0 ] && echo "install: $(wc -l <"$t/install.log") files installed; pkg-config, CMake and moved-prefix consumers give crawl run --json; the Python module runs"
exit $fail
