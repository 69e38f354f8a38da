#!/usr/bin/env bash
# Compares what two tcpcal binaries print for `calibrate` (text and JSON, every method
# that fits the log, stdout, stderr and exit status) on the reference logs of tests/data
# and on a 10,000-row generated log: byte for byte. For a change that must not change any
# output (a speed-up): build main's binary first, then
#
#   tools/compare-calibrate-outputs.sh path/to/tcpcal-before target/release/tcpcal
#
# Exit 0 when every output is the same, 1 (listing the differences) otherwise.
set -uo pipefail
cd "$(dirname "$0")/.."
before=$1
after=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 tools/gen_big_log.py --rows 10000 --out "$work/big10k.csv"
# The same log with gross and small outliers on a few lines (the outlier test's sequential
# deletions and the robust refit).
python3 - "$work/big10k.csv" "$work/outliers10k.csv" <<'PY'
import sys
lines = open(sys.argv[1]).read().split("\n")
for n, dx in [(100, 0.3), (2000, 0.05), (2001, 0.04), (5003, 1.0), (7777, 0.02)]:
    f = lines[n - 1].split(",")
    f[3] = "%.6f" % (float(f[3]) + dx)
    lines[n - 1] = ",".join(f)
open(sys.argv[2], "w").write("\n".join(lines))
PY
logs=(tests/data/*.csv "$work/big10k.csv" "$work/outliers10k.csv")
status=0
runs=0
for log in "${logs[@]}"; do
    for method in virtual-reference stacked joint four-point; do
        for format in text json robust; do
            flags=(calibrate "$log" --method "$method")
            [ "$format" = json ] && flags+=(--json)
            [ "$format" = robust ] && flags+=(--robust)
            for bin in before after; do
                exe=$before
                [ $bin = after ] && exe=$after
                "$exe" "${flags[@]}" >"$work/$bin.out" 2>"$work/$bin.err"
                echo "exit $?" >>"$work/$bin.err"
            done
            runs=$((runs + 1))
            if ! cmp -s "$work/before.out" "$work/after.out" || ! cmp -s "$work/before.err" "$work/after.err"; then
                echo "DIFFERENT: tcpcal ${flags[*]}"
                status=1
            fi
        done
    done
done
echo "compared $runs runs: $([ $status = 0 ] && echo 'all identical' || echo 'differences above')"
exit $status
