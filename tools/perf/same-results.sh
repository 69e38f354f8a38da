#!/usr/bin/env bash
# Checks that a change to a hot path leaves study results bit for bit the same: runs the
# same studies with two tcpcal binaries and compares every summary.json (and every
# sweep point's) apart from the timing fields (elapsed_s, trials_per_s).
#
#   tools/perf/same-results.sh BEFORE_BINARY AFTER_BINARY [WORK_DIR]
#   ALL=1 tools/perf/same-results.sh BEFORE AFTER   # also every scenario, 40 trials a point
#
# The studies: paper_table2 (kinematic errors, the operator's four-point, all its
# methods, its 10,000 trials), paper_table4 (two star styli and a verification, 2,000
# trials), configuration (a sweep of group IK seeds on both arm configurations, 300
# trials a point) and lost_motion (a sweep of backlash, 200 trials a point); sweeps are
# compared by their sweep.csv (full-precision figures). Exit 1 on any difference.
set -euo pipefail
cd "$(dirname "$0")/../.."
before=$1
after=$2
work=${3:-$(mktemp -d)}
studies=(
    "scenarios/paper_table2.toml"
    "scenarios/paper_table4.toml --trials 2000"
    "scenarios/studies/configuration.toml --trials 300"
    "scenarios/studies/lost_motion.toml --trials 200"
)
if [ "${ALL:-0}" = 1 ]; then
    for f in scenarios/*.toml scenarios/studies/*.toml; do
        case $f in scenarios/paper_table2.toml|scenarios/paper_table4.toml) continue ;; esac
        grep -q '^\[study\]' "$f" && studies+=("$f --trials 40")
    done
fi
status=0
for study in "${studies[@]}"; do
    read -r -a args <<<"$study"
    name=$(basename "${args[0]}" .toml)
    for side in before after; do
        bin=$before
        [ $side = after ] && bin=$after
        rm -rf "$work/$side/$name"
        "$bin" run "${args[@]}" --quiet --out "$work/$side/$name" >/dev/null
    done
    if python3 - "$work/before/$name" "$work/after/$name" <<'PY'
import json, pathlib, sys
timing = {"elapsed_s", "trials_per_s"}
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in timing}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
a, b = map(pathlib.Path, sys.argv[1:3])
files = sorted(p.relative_to(a) for p in a.rglob("*") if p.name in ("summary.json", "sweep.csv"))
if not files or files != sorted(p.relative_to(b) for p in b.rglob("*") if p.name in ("summary.json", "sweep.csv")):
    print("different result files"); sys.exit(1)
def load(p):
    return strip(json.loads(p.read_text())) if p.suffix == ".json" else p.read_text()
bad = [str(f) for f in files if load(a / f) != load(b / f)]
print(f"{len(files)} result files compared, {len(bad)} differ {bad[:5]}")
sys.exit(1 if bad else 0)
PY
    then echo "same-results: $name: identical"; else echo "same-results: $name: DIFFERENT"; status=1; fi
done
exit $status
