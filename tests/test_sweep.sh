#!/usr/bin/env bash
# `crawl sweep` run serially, with OpenMP threads and across MPI processes (mpirun): the CSV
# files must be byte-identical (row order included); under mpirun rank 0 alone writes, errors
# come once and every rank exits with the same status; a plain run never initialises MPI.
# Usage (from any directory): CRAWL=build/crawl bash tests/test_sweep.sh
# Exit 0 passed, 1 failed, 77 (ctest: skipped) when mpirun cannot start 2 processes here.
set -u
CRAWL=${CRAWL:?set CRAWL to the crawl binary}
# Runs from any directory: a relative CRAWL is taken from here, then the paths below are the
# source root's.
case $CRAWL in /*) ;; */*) CRAWL=$PWD/$CRAWL ;; esac
cd "$(dirname "$0")/.." || exit 1
PROTO=scenes/prototype.cfg
T=$(mktemp -d) || exit 1
trap 'rm -rf "$T"' EXIT

# mpirun as root needs these two (Open MPI refuses root otherwise); --oversubscribe lets it
# start more ranks than cores. Nothing else is needed in the Debian 12 container; the ob1
# messaging layer (shared memory on one machine) only saves the 0.3 s that each start spends
# probing for UCX / libfabric network devices.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_pml=${OMPI_MCA_pml:-ob1}
# Open MPI's own allocations are not freed at exit: no leak check of mpirun-started processes
# (only matters for crawl_san; ASan and UBSan still check everything else)
MPIENV=(env "ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0")
mpi() { # mpi N ARGS...: crawl ARGS under mpirun -n N (a hang fails after 60 s)
    local np=$1; shift
    "${MPIENV[@]}" timeout 60 mpirun --oversubscribe -n "$np" "$CRAWL" "$@"
}

pass=0 fail=0
check() { # check DESCRIPTION COMMAND... : the command must succeed
    local what=$1; shift
    if "$@"; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL: $what" >&2; fi
}
# run WHO ARGS...: WHO is "serial" (crawl ARGS) or "mpiN" (mpi N ARGS); stdout in $T/out,
# stderr in $T/err, exit status in $rc. A sanitizer report is a failure of its own.
run() {
    local who=$1; shift
    if [ "$who" = serial ]; then "$CRAWL" "$@" >"$T/out" 2>"$T/err"; rc=$?
    else mpi "${who#mpi}" "$@" >"$T/out" 2>"$T/err"; rc=$?; fi
    if grep -qE 'Sanitizer|runtime error' "$T/err"; then
        fail=$((fail + 1)); echo "FAIL: sanitizer report from ($who) crawl $*" >&2; cat "$T/err" >&2
    fi
}
is() { [ "$1" = "$2" ] || { echo "  got '$1', want '$2'" >&2; return 1; }; }
same() { cmp "$1" "$2" || { diff "$1" "$2" | head -5 >&2; return 1; }; }
count() { grep -cF -- "$2" "$1"; } # count FILE TEXT: lines of FILE with TEXT

# 24 points, 4 fail (0.7/0.7 and 0.8/0.8: identical segments); the paper's model (rigid
# anchors, free paths: with the wall's push more designs lose their cycle)
G=(--grid segments.0.lambda=0.7:1:4 --grid segments.1.lambda=0.55:0.8:6)
RIGID=(--set anchors.0.model=rigid --set anchors.1.model=rigid)
ODE=(--engine ode --set drive.cycles=1 --grid segments.0.lambda=0.75:0.85:3)

# ---- serial and OpenMP (analytic engine); a plain run leaves no Open MPI session directory
mkdir "$T/tmp"
OMP_NUM_THREADS=1 TMPDIR=$T/tmp run serial sweep "$PROTO" "${G[@]}" "${RIGID[@]}" --engine analytic --csv "$T/serial.csv"
check "serial sweep exits 0" is "$rc" 0
check "serial sweep: 25 lines" is "$(wc -l <"$T/serial.csv")" 25
check "serial sweep: 4 failed points" is "$(count "$T/serial.csv" ',error,"')" 4
check "a plain sweep does not initialise MPI" is "$(ls -A "$T/tmp")" ""
OMP_NUM_THREADS=2 run serial sweep "$PROTO" "${G[@]}" "${RIGID[@]}" --csv "$T/omp2.csv"
check "2 threads exits 0" is "$rc" 0
check "2 threads: the serial CSV" same "$T/serial.csv" "$T/omp2.csv"
OMP_NUM_THREADS=1 run serial sweep "$PROTO" "${ODE[@]}" --csv "$T/ode_serial.csv"
check "ode sweep exits 0" is "$rc" 0
check "ode sweep: 3 ok points" is "$(count "$T/ode_serial.csv" ',ok,')" 3
OMP_NUM_THREADS=2 run serial sweep "$PROTO" "${ODE[@]}" --csv "$T/ode_omp2.csv"
check "ode sweep, 2 threads: the serial CSV" same "$T/ode_serial.csv" "$T/ode_omp2.csv"

# ---- mpirun
if ! command -v mpirun >/dev/null; then
    mpi_skip="mpirun is not installed"
elif ! timeout 60 mpirun --oversubscribe -n 2 true >"$T/probe" 2>&1; then
    mpi_skip="mpirun -n 2 true fails here: $(head -5 "$T/probe")"
fi
if [ -z "${mpi_skip:-}" ]; then
    OMP_NUM_THREADS=1 run mpi2 sweep "$PROTO" "${G[@]}" "${RIGID[@]}" --engine analytic --csv "$T/mpi2.csv"
    check "mpirun -n 2 exits 0" is "$rc" 0
    check "mpirun -n 2: the serial CSV" same "$T/serial.csv" "$T/mpi2.csv"
    check "mpirun -n 2 with --csv FILE: nothing on stdout" is "$(wc -c <"$T/out")" 0
    check "mpirun -n 2: no temporary files left" is "$(ls "$T" | grep -c 'mpi2.csv.tmp')" 0
    OMP_NUM_THREADS=2 run mpi2 sweep "$PROTO" "${G[@]}" "${RIGID[@]}" --csv -
    check "mpirun -n 2, 2 threads each, --csv -: the serial CSV on stdout" same "$T/serial.csv" "$T/out"
    run mpi3 sweep "$PROTO" "${G[@]}" "${RIGID[@]}" --csv "$T/mpi3.csv" # more ranks than cores
    check "mpirun -n 3 exits 0" is "$rc" 0
    check "mpirun -n 3: the serial CSV" same "$T/serial.csv" "$T/mpi3.csv"
    run serial sweep "$PROTO" --grid segments.0.lambda=0.8:0.8:1 --csv "$T/one.csv"
    run mpi2 sweep "$PROTO" --grid segments.0.lambda=0.8:0.8:1 --csv "$T/one_mpi.csv"
    check "one point on 2 ranks (rank 1 idle) exits 0" is "$rc" 0
    check "one point on 2 ranks: the serial CSV" same "$T/one.csv" "$T/one_mpi.csv"
    run mpi2 sweep "$PROTO" "${G[@]}" "${RIGID[@]}"
    check "mpirun summary exits 0" is "$rc" 0
    check "mpirun: one summary line, from rank 0" is "$(wc -l <"$T/out")" 1
    check "mpirun summary counts the points" is "$(count "$T/out" '24 points (4 failed)')" 1
    if command -v jq >/dev/null; then
        run mpi2 sweep "$PROTO" "${G[@]}" "${RIGID[@]}" --json
        check "mpirun --json: one document with the points" \
            jq -se 'length == 1 and .[0].points == 24 and .[0].failed == 4' "$T/out" >/dev/null
        # crawl hands over to crawl-mpi (execv): the command line stays the one given
        check "mpirun --json: the provenance's command line is crawl's" \
            jq -e --arg c "$CRAWL" '.provenance.command_line[0:2] == [$c, "sweep"]' "$T/out" >/dev/null
    fi
    run mpi2 sweep "$PROTO" "${ODE[@]}" --csv "$T/ode_mpi.csv"
    check "ode sweep under mpirun -n 2 exits 0" is "$rc" 0
    check "ode sweep under mpirun -n 2: the serial CSV" same "$T/ode_serial.csv" "$T/ode_mpi.csv"

    # outputs are opened on rank 0 before the run: a failure there stops every rank
    run mpi2 sweep "$PROTO" "${G[@]}" "${RIGID[@]}" --csv "$T/nodir/x.csv"
    check "unwritable --csv under mpirun exits 1 (no hang)" is "$rc" 1
    check "unwritable --csv: the message once" is "$(count "$T/err" "--csv $T/nodir/x.csv: the directory")" 1
    run mpi2 sweep "$PROTO" "${G[@]}" "${RIGID[@]}" --csv "$PROTO"
    check "--csv onto the scene under mpirun exits 2" is "$rc" 2

    # errors: the message once, and mpirun's exit status
    run mpi2 sweep tests/scenes/range_lambda.cfg "${G[@]}" --csv "$T/bad.csv"
    check "bad scene under mpirun exits 2" is "$rc" 2
    check "bad scene: the message once" is "$(count "$T/err" 'segments.1.lambda: 1.5 is out of range')" 1
    check "bad scene: no CSV" [ ! -e "$T/bad.csv" ]
    # each rank's own exit status (via bash; mpirun told not to abort the job at the first
    # non-zero status, which costs it 1 s, so $rc is not crawl's here)
    ranks() { # ranks ARGS...: mpirun -n 2 crawl ARGS; "COUNT x STATUS;"... in $T/rcs
        rm -f "$T"/rcs.*
        "${MPIENV[@]}" OMPI_MCA_orte_abort_on_non_zero_status=0 timeout 60 mpirun \
            --oversubscribe -n 2 bash -c \
            '"$0" "$@"; s=$?; echo "$s" >"'"$T"'/rcs.$OMPI_COMM_WORLD_RANK"; exit "$s"' \
            "$CRAWL" "$@" >"$T/out" 2>"$T/err"
        cat "$T"/rcs.* 2>/dev/null | sort | uniq -c | awk '{ printf "%s x %s;", $1, $2 }' >"$T/rcs"
    }
    ranks sweep tests/scenes/range_lambda.cfg "${G[@]}"
    check "bad scene: both ranks exit 2" is "$(cat "$T/rcs")" "2 x 2;"
    check "bad scene: one message" is "$(count "$T/err" 'crawl: ')" 1
    ranks sweep "$PROTO" --grid foo=1:2:3
    check "bad grid key: both ranks exit 2" is "$(cat "$T/rcs")" "2 x 2;"
    check "bad grid key: one message" is "$(count "$T/err" 'crawl: ')" 1
    ranks sweep "$PROTO" "${G[@]}" "${RIGID[@]}" --csv "$T/no/such/dir.csv" # fails on rank 0 only
    check "unwritable CSV: both ranks exit 1" is "$(cat "$T/rcs")" "2 x 1;"
    check "unwritable CSV: the message once" is "$(count "$T/err" 'crawl: ')" 1
    ranks sweep "$PROTO" "${G[@]}" "${RIGID[@]}" --csv "$T/ok.csv"
    check "a good sweep: both ranks exit 0" is "$(cat "$T/rcs")" "2 x 0;"
    check "a good sweep through bash: the serial CSV" same "$T/serial.csv" "$T/ok.csv"
fi

echo "test_sweep.sh: $pass passed, $fail failed"
[ "$fail" -eq 0 ] || exit 1
if [ -n "${mpi_skip:-}" ]; then
    echo "test_sweep.sh: SKIPPED the mpirun checks: $mpi_skip" >&2
    exit 77
fi
exit 0
