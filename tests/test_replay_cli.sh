#!/usr/bin/env bash
# crawl run --animate / --frame end to end (sim/io/replay.h): the options' errors (exit 2,
# naming the option and what is allowed), the three formats written (also through /dev/null),
# and the still of the 3D view: complete PNG and SVG files, not blank (the SVG's filled
# shapes), different at two times (before and after the first stretch jump).
# Usage (from any directory): CRAWL=build/crawl bash tests/test_replay_cli.sh
set -u
# shellcheck source=tests/cli_common.sh
. "$(dirname "$0")/cli_common.sh"

# errors: exit 2 before any work, nothing written
run run $PROTO --animate "$T/x.obj"
check "--animate .obj: exit 2" is $rc 2
check "--animate .obj: the allowed extensions" has "$T/err" "allowed: NAME with one of the extensions .html, .htm, .glb, .gltf"
check "--animate .obj: no file" test ! -e "$T/x.obj"
run run $PROTO --frame 3
check "--frame without --plot: exit 2" is $rc 2
check "--frame without --plot: says so" has "$T/err" "--frame 3: needs --plot"
for bad in abc -1 nan inf 3x ''; do
    run run $PROTO --frame "$bad" --plot "$T/bad.png"
    check "--frame '$bad': exit 2" is $rc 2
    check "--frame '$bad': the allowed range" has "$T/err" "allowed: s, a finite number >= 0"
done
check "bad --frame: no file" test ! -e "$T/bad.png"
run run $PROTO --animate "$T/nodir/x.html"
check "--animate into a missing directory: exit 1" is $rc 1
check "--animate into a missing directory: says so" has "$T/err" "does not exist"

# the formats, also through a device
for f in replay.html replay.HTM replay.glb replay.gltf; do
    run run $PROTO --cycles 1 --animate "$T/$f"
    check "--animate $f: exit 0" is $rc 0
    check "--animate $f: written" test -s "$T/$f"
done
check "the page: starts as HTML" has "$T/replay.html" "<!DOCTYPE html>"
check "the page: fetches nothing (no src= or href= to load)" bash -c "! grep -Eq '<(script|link|img)[^>]*(src|href)=' '$T/replay.html'"
check "glb: the magic" is "$(head -c 4 "$T/replay.glb")" glTF
check "gltf: the JSON's asset" has "$T/replay.gltf" '"asset":{"version":"2.0"'
run run $PROTO --cycles 1 --animate /dev/null
check "--animate /dev/null (no extension): exit 2" is $rc 2
mkfifo "$T/fifo.html" && { cat "$T/fifo.html" >"$T/from_fifo" & }
run run $PROTO --cycles 1 --animate "$T/fifo.html"
wait
check "--animate through a FIFO: exit 0" is $rc 0
check "--animate through a FIFO: the page, whole" cmp -s "$T/from_fifo" "$T/replay.html"
check "--animate: the stage timed" has "$T/out" "animate"

# the still, at two times around the first stretch jump (3.2 s, 3.35 s on the prototype)
for t in 3.2 3.35; do
    run run $PROTO --cycles 1 --frame $t --plot "$T/still_$t.svg"
    check "--frame $t --plot SVG: exit 0" is $rc 0
    check "--frame $t: a complete SVG" has "$T/still_$t.svg" "</svg>"
    n=$(grep -o 'fill:rgb([^)]*)' "$T/still_$t.svg" | grep -vc 'fill:rgb(100%,100%,100%)')
    check "--frame $t: not blank ($n coloured shapes)" test "$n" -gt 300
done
check "the stills at 3.2 s and 3.35 s differ" bash -c "! cmp -s '$T/still_3.2.svg' '$T/still_3.35.svg'"
run run $PROTO --cycles 1 --frame 3.2 --plot "$T/still.png"
check "--frame --plot PNG: exit 0" is $rc 0
check "--frame --plot PNG: the signature" is "$(head -c 8 "$T/still.png" | od -An -tx1 | tr -d ' \n')" 89504e470d0a1a0a
check "--frame --plot PNG: not tiny" test "$(stat -c %s "$T/still.png")" -gt 20000
run run $PROTO --cycles 1 --frame 1e9 --plot "$T/late.png"
check "--frame past the end: the last frame" is $rc 0
check "--frame past the end: drawn" test -s "$T/late.png"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
