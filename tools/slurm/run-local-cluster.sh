#!/usr/bin/env bash
# A real one-node Slurm cluster run of a sharded study, compared with a single run.
#
# Installs Debian's slurm-wlm and munge if missing (apt-get, as root), starts munged,
# slurmctld and slurmd directly (no systemd) with every pid, log, spool and state file under
# one temporary folder, waits for the node to be idle, submits tools/slurm/study.sbatch as an
# array of N shards with `sbatch --wait`, merges the shards with `tcpcal merge`, runs the same
# study once without shards, and compares the two summary.json files apart from timing
# (tools/slurm/compare_summaries.py). The daemons are stopped on exit, whatever happens.
#
# Usage: tools/slurm/run-local-cluster.sh
# Environment (all optional):
#   SCENARIO  the scenario (default scenarios/paper_table2.toml)
#   TRIALS    trials of the whole study (default 2000)
#   SHARDS    number of array tasks (default 4)
#   TCPCAL    a tcpcal binary to use instead of building one (`cargo build --release --locked`)
#   KEEP=1    keep the temporary folder (logs, shards, results) after a successful run
# Relative paths in SCENARIO and TCPCAL are taken from the current directory.
# Exit status 0 when the merged and the single summary.json agree, 1 otherwise (the message
# says which step failed; the temporary folder with the daemons' logs is kept).
set -euo pipefail
repo=$(realpath "$(dirname "$0")/../..")
here="$repo/tools/slurm"

fail() {
    echo "run-local-cluster: FAILED: $*" >&2
    exit 1
}

# Relative paths are taken from where the script is called; merge reloads the scenario from
# the path the shards saw, so every path handed on is absolute.
SCENARIO="$(realpath "${SCENARIO:-$repo/scenarios/paper_table2.toml}")"
[ -f "$SCENARIO" ] || fail "no scenario $SCENARIO"
TRIALS="${TRIALS:-2000}"
SHARDS="${SHARDS:-4}"
case "$TRIALS$SHARDS" in *[!0-9]*) fail "TRIALS and SHARDS must be whole numbers" ;; esac
[ "$SHARDS" -ge 1 ] || fail "SHARDS must be at least 1"
if [ -n "${TCPCAL:-}" ]; then
    TCPCAL="$(realpath "$TCPCAL")"
    [ -x "$TCPCAL" ] || fail "TCPCAL=$TCPCAL is not an executable"
fi
cd "$repo"

# step NAME COMMAND...: runs COMMAND in a subshell with `set -e` (which bash ignores in a
# function called from `if` or `||`), prints how long it took; a failure names the step.
# The subshell runs in the background and is waited for, so that a signal to this script
# stops the daemons at once rather than when the step ends.
step_pid=""
step() {
    local name=$1 started status=0
    shift
    echo "== ${name}"
    started=$(date +%s%N)
    (
        set -e
        "$@"
    ) <&0 &
    step_pid=$!
    wait "$step_pid" || status=$?
    step_pid=""
    local ms=$((($(date +%s%N) - started) / 1000000))
    printf '== %s: %d.%d s\n' "$name" $((ms / 1000)) $((ms % 1000 / 100))
    [ "$status" -eq 0 ] || fail "${name} (exit status ${status})"
}

[ "$(id -u)" -eq 0 ] || fail "run as root (it installs packages and starts the Slurm daemons)"
total_started=$(date +%s)

install_packages() {
    if command -v munged >/dev/null && command -v slurmctld >/dev/null &&
        command -v slurmd >/dev/null && command -v sbatch >/dev/null; then
        echo "slurm-wlm and munge are installed: $(slurmctld -V), munge $(munged -V 2>&1 | awk '{print $1}')"
        return 0
    fi
    command -v apt-get >/dev/null || { echo "no apt-get: install slurm-wlm and munge by hand" >&2; return 1; }
    export DEBIAN_FRONTEND=noninteractive
    # The package lists may be missing or stale (a 404 on a superseded .deb): update, retry once.
    apt-get install -y -q --no-install-recommends slurm-wlm munge ||
        { apt-get update -q && apt-get install -y -q --no-install-recommends slurm-wlm munge; }
    slurmctld -V
}
step "install slurm-wlm and munge (if missing)" install_packages

if [ -z "${TCPCAL:-}" ]; then
    if ! command -v cargo >/dev/null 2>&1 && [ -f "$HOME/.cargo/env" ]; then
        # shellcheck source=/dev/null
        . "$HOME/.cargo/env"
    fi
    step "cargo build --release --locked" cargo build --release --locked --quiet
    TCPCAL="$repo/target/release/tcpcal"
fi

dir=$(mktemp -d /tmp/tcpcal-slurm.XXXXXX)
mkdir -p "$dir"/{munge,state,spool,run,log,jobs,shards}
chmod 0711 "$dir" # munged wants its socket reachable by everyone
export SLURM_CONF="$dir/slurm.conf"
ok=0

stop_daemons() {
    local status=$? name pid
    trap - EXIT INT TERM
    if [ -n "$step_pid" ]; then
        # An interrupted step: end it and its children (sbatch --wait would poll a dead slurmctld).
        for pid in $(ps -o pid= --ppid "$step_pid" 2>/dev/null) "$step_pid"; do
            kill "$pid" 2>/dev/null || true
        done
    fi
    if [ -f "$dir/run/slurmctld.pid" ] && [ -n "$(squeue -h 2>/dev/null)" ]; then
        # Left-over tasks (a timeout, an interrupt): cancel them while slurmd can still kill them.
        scancel --quiet --name=tcpcal-shard 2>/dev/null || true
        for _ in $(seq 30); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.5; done
    fi
    for name in slurmd slurmctld munged; do
        [ -f "$dir/run/$name.pid" ] || continue
        pid=$(cat "$dir/run/$name.pid")
        kill "$pid" 2>/dev/null || continue
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$pid" 2>/dev/null || true
    done
    if [ "$ok" -eq 1 ] && [ "${KEEP:-0}" != 1 ]; then
        rm -rf "$dir"
    else
        echo "run-local-cluster: logs, shards and results kept in $dir" >&2
        if [ "$ok" -ne 1 ]; then
            for log in "$dir"/log/*.log; do
                if [ -f "$log" ]; then
                    echo "--- last lines of $log" >&2
                    tail -n 15 "$log" >&2
                fi
            done
        fi
    fi
    echo "== stopped the daemons; total $(($(date +%s) - total_started)) s"
    exit "$status"
}
trap stop_daemons EXIT
trap 'exit 130' INT TERM

# Two free TCP ports for slurmctld and slurmd (a default 6817/6818 may be taken).
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("", 0))
print(*(x.getsockname()[1] for x in s))')

start_munged() {
    # Our own key and socket: a system munged (or its key) is left alone.
    if command -v mungekey >/dev/null; then
        mungekey --create --keyfile="$dir/munge/munge.key"
    else
        dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
    fi
    chmod 0400 "$dir/munge/munge.key"
    munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
        --pid-file="$dir/run/munged.pid" --log-file="$dir/log/munged.log" \
        --seed-file="$dir/munge/munged.seed"
    # A credential round trip through our socket.
    munge --socket="$dir/munge/munge.socket" -n | unmunge --socket="$dir/munge/munge.socket" >/dev/null
}
step "start munged" start_munged

node=$(hostname -s)
write_conf() {
    local node_line
    node_line=$(slurmd -C | head -n 1)
    case "$node_line" in
        NodeName=*) ;;
        *) echo "slurmd -C printed no NodeName line: $node_line" >&2; return 1 ;;
    esac
    node_line="NodeName=${node} NodeAddr=127.0.0.1 ${node_line#NodeName=* }"
    sed -e "s|@DIR@|$dir|g" -e "s|@HOST@|$node(127.0.0.1)|g" -e "s|@NODE@|$node|g" \
        -e "s|@CTLD_PORT@|$ctld_port|g" -e "s|@SLURMD_PORT@|$slurmd_port|g" \
        -e "s|@NODE_LINE@|$node_line|g" "$here/slurm.conf.in" >"$SLURM_CONF"
    echo "node: $node_line (slurmctld port $ctld_port, slurmd port $slurmd_port)"
}
step "write slurm.conf (slurmd -C)" write_conf

start_slurm() {
    slurmctld -f "$SLURM_CONF"
    slurmd -f "$SLURM_CONF" -N "$node"
}
step "start slurmctld and slurmd" start_slurm

wait_idle() {
    local state="" i
    for i in $(seq 120); do
        state=$(sinfo -h -N -n "$node" -o %T 2>/dev/null || true)
        case "$state" in
            idle)
                sinfo -N -l
                return 0
                ;;
            # Past the first seconds, a drained or down node will not come back by itself.
            *drain* | *down* | *fail*) [ "$i" -lt 20 ] || break ;;
        esac
        sleep 0.5
    done
    echo "node ${node} not idle (state: ${state:-no answer from slurmctld})" >&2
    sinfo -R >&2 || true
    return 1
}
step "wait until sinfo shows ${node} idle" wait_idle

submit() {
    # --wait: returns when every task has ended, with the highest exit status of the tasks.
    timeout 900 sbatch --wait --quiet --array="1-${SHARDS}" --chdir="$repo" \
        --output="$dir/jobs/shard-%a.out" --time=30 \
        --export="ALL,TCPCAL=$TCPCAL,TCPCAL_SCENARIO=$SCENARIO,TCPCAL_TRIALS=$TRIALS,TCPCAL_SHARDS=$dir/shards" \
        "$here/study.sbatch" || {
        local status=$?
        for f in "$dir"/jobs/shard-*.out; do
            if [ -f "$f" ]; then
                echo "--- $f" >&2
                cat "$f" >&2
            fi
        done
        return "$status"
    }
    for k in $(seq "$SHARDS"); do
        [ -s "$dir/shards/$k/partial.json" ] || { echo "shard $k wrote no partial.json" >&2; return 1; }
        head -n 1 "$dir/jobs/shard-$k.out"
    done
}
step "sbatch --wait --array=1-${SHARDS} (${TRIALS} trials of $(basename "$SCENARIO"))" submit

# A gate's verdict (exit status 1) is part of the result, not a failure of this test: the
# merged and the single run must give the same verdict, which compare_summaries checks too.
# tcpcal_status NAME COMMAND...: runs tcpcal, keeps its output in $dir/NAME.txt and its exit
# status in $dir/NAME.status; exit status 2 or more (bad input, a crash) is a failure.
tcpcal_status() {
    local name=$1 status=0
    shift
    "$@" >"$dir/$name.txt" || status=$?
    cat "$dir/$name.txt"
    echo "$status" >"$dir/$name.status"
    [ "$status" -le 1 ]
}
shard_dirs=()
for k in $(seq "$SHARDS"); do shard_dirs+=("$dir/shards/$k"); done
step "tcpcal merge (${SHARDS} shards)" \
    tcpcal_status merged "$TCPCAL" merge "${shard_dirs[@]}" --out "$dir/merged"
step "tcpcal run (one run, the same study)" \
    tcpcal_status single "$TCPCAL" run "$SCENARIO" --trials "$TRIALS" --quiet --out "$dir/single"

compare() {
    python3 "$here/compare_summaries.py" "$dir/merged/summary.json" "$dir/single/summary.json" "$TRIALS" &&
        if ! cmp -s "$dir/merged.status" "$dir/single.status"; then
            echo "exit status: merge $(cat "$dir/merged.status"), single run $(cat "$dir/single.status")" >&2
            return 1
        fi
}
step "compare merged and single summary.json" compare
ok=1
echo "run-local-cluster: PASS: ${SHARDS} Slurm array shards merged = one run (${TRIALS} trials of $(basename "$SCENARIO"))"
