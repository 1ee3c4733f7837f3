# Sourced by the command-line tests (tests/test_cli.sh, tests/test_replay_cli.sh): CRAWL
# resolved (a relative path is taken from the caller's directory), the working directory the
# source root, a temporary directory $T removed on exit, and the check helpers. Exit 2 when
# CRAWL is unset or the set-up fails.
CRAWL=${CRAWL:?set CRAWL to the crawl binary}
case $CRAWL in /*) ;; */*) CRAWL=$PWD/$CRAWL ;; esac
cd "$(dirname "${BASH_SOURCE[0]}")/.." || exit 2
PROTO=scenes/prototype.cfg
T=$(mktemp -d) || exit 2
trap 'rm -rf "$T"' EXIT

pass=0 fail=0
check() { # check DESCRIPTION COMMAND... : the command must succeed
    local what=$1; shift
    if "$@"; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL: $what" >&2; fi
}
# run ARGS...: crawl's stdout in $T/out, stderr in $T/err, exit status in $rc. A sanitizer
# report is a failure of its own.
run() {
    "$CRAWL" "$@" >"$T/out" 2>"$T/err"; rc=$?
    if grep -qE 'Sanitizer|runtime error' "$T/err"; then
        fail=$((fail + 1)); echo "FAIL: sanitizer report from: crawl $*" >&2; cat "$T/err" >&2
    fi
}
is() { [ "$1" = "$2" ] || { echo "  got '$1', want '$2'" >&2; return 1; }; }
has() { grep -qF -- "$2" "$1" || { echo "  $1 lacks '$2':" >&2; head -3 "$1" >&2; return 1; }; }
