#!/usr/bin/env bash
# Performance guard that does not flap: counts instructions (valgrind --tool=callgrind,
# repeatable for the same binary and inputs whatever else the machine is doing) for a
# fixed small study and two fixed calibrations, and compares them with the counts
# committed in tools/perf/numbers.txt. Fails (exit 1) when any count is more than 5 %
# above its committed value; says so when one is more than 5 % below (commit the new
# numbers with --update). Counts move with the compiler: the numbers file records the
# rustc that made them, and a different rustc is reported (compare with care).
#
#   tools/perf-guard.sh            # build the release binary, measure, compare
#   tools/perf-guard.sh --update   # measure and rewrite tools/perf/numbers.txt
#   TCPCAL=path/to/tcpcal tools/perf-guard.sh   # measure that binary instead
#
# Not run by .ci/run (it needs a release build, ~3 minutes more); run it before merging
# anything that touches a hot path.
set -euo pipefail
cd "$(dirname "$0")/.."
NUMBERS=tools/perf/numbers.txt
TOLERANCE_PERCENT=5
update=0
[ "${1:-}" = "--update" ] && update=1

command -v valgrind >/dev/null || { echo "perf-guard: valgrind is needed (apt-get install valgrind)" >&2; exit 2; }
if [ -z "${TCPCAL:-}" ]; then
    cargo build --release --locked --quiet
    TCPCAL=target/release/tcpcal
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 tools/gen_big_log.py --rows 10000 --out "$work/log.csv"

# instructions NAME ARGS...: the total instruction count of `tcpcal ARGS...`.
instructions() {
    local name=$1; shift
    valgrind --tool=callgrind --callgrind-out-file="$work/$name.cg" "$TCPCAL" "$@" \
        >"$work/$name.out" 2>"$work/$name.err" || { cat "$work/$name.err" >&2; exit 2; }
    grep -E '^==[0-9]+== Collected : ' "$work/$name.err" | awk '{print $4}'
}

declare -A measured
measured[study_paper_table2_100_trials]=$(instructions study run scenarios/paper_table2.toml \
    --trials 100 --threads 1 --quiet --out "$work/study")
measured[calibrate_10000_rows_virtual_reference]=$(instructions vr calibrate "$work/log.csv" \
    --method virtual-reference)
measured[calibrate_10000_rows_joint]=$(instructions joint calibrate "$work/log.csv" --method joint)
rustc_version=$(rustc --version)

if [ $update = 1 ]; then
    {
        echo "# tools/perf-guard.sh: instruction counts (valgrind --tool=callgrind)"
        echo "# rustc: $rustc_version"
        for k in $(printf '%s\n' "${!measured[@]}" | sort); do echo "$k ${measured[$k]}"; done
    } >"$NUMBERS"
    cat "$NUMBERS"
    exit 0
fi

[ -f "$NUMBERS" ] || { echo "perf-guard: no $NUMBERS; run with --update first" >&2; exit 2; }
committed_rustc=$(sed -n 's/^# rustc: //p' "$NUMBERS")
if [ "$committed_rustc" != "$rustc_version" ]; then
    echo "perf-guard: note: the numbers were made by $committed_rustc, this is $rustc_version"
fi
status=0
while read -r name count; do
    case $name in '#'*|'') continue ;; esac
    now=${measured[$name]:-}
    if [ -z "$now" ]; then echo "perf-guard: $name is not measured any more" >&2; status=1; continue; fi
    change=$(python3 -c "print(f'{100.0 * ($now - $count) / $count:+.2f}')")
    verdict=ok
    if python3 -c "import sys; sys.exit(0 if $now > $count * (1 + $TOLERANCE_PERCENT / 100) else 1)"; then
        verdict="REGRESSION (more than $TOLERANCE_PERCENT %)"; status=1
    elif python3 -c "import sys; sys.exit(0 if $now < $count * (1 - $TOLERANCE_PERCENT / 100) else 1)"; then
        verdict="faster: commit the new numbers with --update"
    fi
    printf '%-42s %15s instructions, committed %15s (%s %%): %s\n' "$name" "$now" "$count" "$change" "$verdict"
done <"$NUMBERS"
exit $status
