#!/usr/bin/env bash
# The layer rule (CMakeLists.txt): each layer includes only its own headers and those of the
# layers below it, and only the libraries its CMake target links:
#
#   model   model/        GSL, libm
#   engine  sim/engine/   + ODE
#   io      sim/io/       + libconfig, jansson, PLplot, libcsv, nettle
#   study   sim/study/    + OpenMP
#   kcrawl  sim/kcrawl/   the library's C API (libkcrawl.so)
#   cli     sim/cli/      + MPI
#
# Usage:
#   tests/check_layers.sh [SOURCE_DIR]       every #include (and #pragma omp) of model/ and
#                                            sim/: prints each offending FILE:LINE with the
#                                            rule it breaks; exit 1 if any, 0 if none
#   tests/check_layers.sh --links BINARY [LINKS]
#                                            a program linked against kc_engine alone: its
#                                            shared libraries (ldd) must include libode and
#                                            libgsl and none of libplplot, libjansson,
#                                            libconfig, libcsv, libnettle, libgomp, libmpi; LINKS, the
#                                            libraries CMake links it with, one a line
#                                            (tests/CMakeLists.txt kc_link_closure: ldd does
#                                            not see a library the linker dropped as unused),
#                                            must hold kc_engine and no layer or library above
#   tests/check_layers.sh --self-test        the checker on a small tree with known
#                                            offenders (and on a clean one)
# SOURCE_DIR defaults to the directory above this script. Exit 2: bad usage.
set -u
export LC_ALL=C
RE_OMP='^[[:space:]]*#[[:space:]]*pragma[[:space:]]+omp'
RE_INC='^[[:space:]]*#[[:space:]]*include[[:space:]]*([<"])([^">]+)[">]'

layer_of() { # layer_of PATH (relative to the source root): the layer's rank in $R, or -1
    case $1 in
    model/*) R=0 ;;
    sim/engine/*) R=1 ;;
    sim/io/*) R=2 ;;
    sim/study/*) R=3 ;;
    sim/kcrawl/*) R=4 ;;
    sim/cli/*) R=5 ;;
    *) R=-1 ;;
    esac
}
NAMES=(model engine io study kcrawl cli)

# lib_rank HEADER: in $R the rank of the lowest layer allowed to include the system HEADER (0: any)
lib_rank() {
    case $1 in
    ode/*) R=1 ;;
    libconfig.h | jansson.h | plplot.h | plplot/* | plConfig.h | csv.h | nettle/*) R=2 ;;
    omp.h) R=3 ;;
    mpi.h) R=5 ;;
    *) R=0 ;;
    esac
}

# check_tree ROOT: the offences of ROOT's model/ and sim/ on stdout, one a line; the count
# of offences as the exit status (at most 1)
check_tree() {
    local root=$1 bad=0 f rel rank line n inc target trank req
    [ -d "$root/model" ] && [ -d "$root/sim" ] || {
        echo "check_layers: $root: no model/ and sim/ directories" >&2
        return 2
    }
    while IFS= read -r -d '' f; do
        rel=${f#"$root"/}
        layer_of "$rel"
        rank=$R
        if [ "$rank" -lt 0 ]; then
            echo "$rel: not in a layer (model/, sim/engine/, sim/io/, sim/study/, sim/kcrawl/, sim/cli/)"
            bad=1
            continue
        fi
        n=0
        while IFS= read -r line || [ -n "$line" ]; do
            n=$((n + 1))
            # OpenMP below the study layer would compile, silently serial (no -fopenmp there)
            if [[ $line =~ $RE_OMP ]] && [ "$rank" -lt 3 ]; then
                echo "$rel:$n: #pragma omp in the ${NAMES[$rank]} layer (OpenMP: study and above)"
                bad=1
                continue
            fi
            [[ $line =~ $RE_INC ]] || continue
            inc=${BASH_REMATCH[2]}
            if [ "${BASH_REMATCH[1]}" = '<' ]; then
                lib_rank "$inc"
                req=$R
                if [ "$req" -gt "$rank" ]; then
                    echo "$rel:$n: <$inc> in the ${NAMES[$rank]} layer (its library is linked from the ${NAMES[$req]} layer up)"
                    bad=1
                fi
                continue
            fi
            # "..." : from the root (the include directory), else next to the including file
            if [ -e "$root/$inc" ] || [[ $inc == model/* || $inc == sim/* || $inc == tests/* ]]; then
                target=$inc
            else
                target=$(realpath -m --relative-to="$root" "$(dirname "$f")/$inc")
            fi
            case $target in
            tests/*)
                echo "$rel:$n: \"$inc\": the layers include no test header"
                bad=1
                continue
                ;;
            esac
            layer_of "$target"
            trank=$R
            if [ "$trank" -gt "$rank" ]; then
                echo "$rel:$n: \"$inc\": the ${NAMES[$rank]} layer includes the ${NAMES[$trank]} layer above it"
                bad=1
            elif [ "$trank" -lt 0 ] && [ "${BASH_REMATCH[1]}" = '"' ]; then
                echo "$rel:$n: \"$inc\": not a header of a layer"
                bad=1
            fi
        done <"$f"
    done < <(find "$root/model" "$root/sim" -type f \( -name '*.c' -o -name '*.h' \) -print0 | sort -z)
    return $bad
}

check_links() {
    local bin=$1 links=${2:-} libs
    [ -x "$bin" ] || { echo "check_layers: $bin: not an executable" >&2; return 2; }
    libs=$(ldd "$bin") || { echo "check_layers: ldd $bin failed" >&2; return 2; }
    local bad=0 l
    for l in libode libgsl; do # the check sees the libraries at all
        grep -q "$l" <<<"$libs" || { echo "$bin: does not need $l (ldd):"; echo "$libs"; bad=1; }
    done
    for l in libplplot libjansson libconfig libcsv libnettle libgomp libmpi; do
        if grep -q "$l" <<<"$libs"; then
            echo "$bin: needs $l, a library of a layer above the engine: $(grep "$l" <<<"$libs" | head -1)"
            bad=1
        fi
    done
    if [ -n "$links" ]; then
        [ -r "$links" ] || { echo "check_layers: $links: cannot read" >&2; return 2; }
        grep -qx kc_engine "$links" || { echo "$links: no kc_engine"; bad=1; }
        local above
        above=$(grep -E '^kc_(io|study|sim)|PkgConfig::(LIBCONFIG|JANSSON|PLPLOT|NETTLE)|OpenMP::|MPI::|lib(config|jansson|plplot|csv|nettle|gomp|omp|mpi)[^/]*$' "$links")
        if [ -n "$above" ]; then
            echo "$links: links above the engine:" $above
            bad=1
        fi
    fi
    [ $bad = 0 ] && echo "$bin: needs $(grep -oE 'lib(ode|gsl|gslcblas|m)\.so[.0-9]*' <<<"$libs" | sort -u | tr '\n' ' ')and no library above the engine"
    return $bad
}

self_test() {
    local t fail=0 out want
    t=$(mktemp -d) || return 2
    trap 'rm -rf "$t"' RETURN
    mkdir -p "$t/model" "$t/sim/engine" "$t/sim/io" "$t/sim/study" "$t/sim/cli"
    printf '#include "model/a.h"\n#include <math.h>\n#include <gsl/gsl_math.h>\n' >"$t/model/a.c"
    : >"$t/model/a.h"
    printf '#include "sim/engine/e.h"\n#include "model/a.h"\n#include <ode/ode.h>\n' >"$t/sim/engine/e.c"
    : >"$t/sim/engine/e.h"
    printf '#include "sim/engine/e.h"\n#include <jansson.h>\n#include "s.h"\n' >"$t/sim/io/i.c"
    printf '#include "sim/io/i.h"\n#pragma omp parallel\n#include <omp.h>\n' >"$t/sim/study/s.c"
    printf '#include "sim/study/s.h"\n#include <mpi.h>\n' >"$t/sim/cli/c.c"
    : >"$t/sim/io/i.h"
    : >"$t/sim/io/s.h"
    : >"$t/sim/study/s.h"
    out=$(check_tree "$t")
    [ $? = 0 ] || { echo "self-test: a clean tree fails:"; echo "$out"; fail=1; }
    # the offences, one of each kind
    printf '#include <stdio.h>\n  #  include "sim/engine/e.h"\n#include <ode/ode.h>\n' >"$t/model/bad.c"
    printf '#include "../io/i.h"\n#include <plplot.h>\n#pragma omp parallel for\n' >"$t/sim/engine/bad.h"
    printf '#include "sim/cli/c.h"\n#include "sim/study/s.h"\n#include <omp.h>\n' >"$t/sim/io/bad.c"
    printf '#include <string.h>\n\n#include "sim/cli/c.h"\n#include <mpi.h>\n' >"$t/sim/study/bad.c"
    printf '#include "tests/check.h"\n' >"$t/sim/cli/bad.c"
    printf 'int x;\n' >"$t/sim/loose.c"
    : >"$t/sim/cli/c.h"
    out=$(check_tree "$t")
    local rc=$?
    [ $rc = 1 ] || { echo "self-test: offences give exit $rc, not 1"; fail=1; }
    want=$(printf '%s\n' model/bad.c:2 model/bad.c:3 sim/cli/bad.c:1 sim/engine/bad.h:1 \
        sim/engine/bad.h:2 sim/engine/bad.h:3 sim/io/bad.c:1 sim/io/bad.c:2 sim/io/bad.c:3 \
        sim/loose.c sim/study/bad.c:3 sim/study/bad.c:4)
    local got
    got=$(sed 's/: .*//' <<<"$out" | sort)
    if [ "$got" != "$want" ]; then
        echo "self-test: offences found (FILE:LINE):" $got
        echo "  expected:" $want
        echo "$out"
        fail=1
    fi
    [ $fail = 0 ] && echo "self-test: $(wc -l <<<"$out") offences found, as planted; a clean tree passes"
    return $fail
}

case ${1:-} in
--links)
    [ $# = 2 ] || [ $# = 3 ] || { echo "usage: $0 --links BINARY [LINKS]" >&2; exit 2; }
    check_links "$2" "${3:-}"
    exit $?
    ;;
--self-test)
    self_test
    exit $?
    ;;
-*)
    echo "usage: $0 [SOURCE_DIR] | --links BINARY [LINKS] | --self-test" >&2
    exit 2
    ;;
esac
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
root=${root%/}
out=$(check_tree "$root")
rc=$?
if [ $rc = 0 ]; then
    echo "check_layers: $(find "$root/model" "$root/sim" -type f \( -name '*.c' -o -name '*.h' \) | wc -l) files of model/ and sim/ include no layer above their own and no library of one"
elif [ $rc = 1 ]; then
    echo "$out"
    echo "check_layers: $(wc -l <<<"$out") offences (the layers: model <- engine <- io <- study <- kcrawl <- cli)" >&2
fi
exit $rc
