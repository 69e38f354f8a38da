#!/bin/bash
# One shard of a sharded tcpcal study, as a Slurm array task: task K of an array 1-N runs
# `tcpcal run SCENARIO --shard K/N` into $TCPCAL_SHARDS/K. run-local-cluster.sh submits it
# with `sbatch --wait --array=1-N --export=ALL,...`; any cluster can use it the same way:
#   TCPCAL=/path/to/tcpcal TCPCAL_SCENARIO=$PWD/scenarios/paper_table2.toml \
#   TCPCAL_TRIALS=10000000 TCPCAL_SHARDS=$PWD/shards sbatch --array=1-16 tools/slurm/study.sbatch
#   # then, once every task has ended: tcpcal merge shards/* --out results/paper_table2_big
#SBATCH --job-name=tcpcal-shard
#SBATCH --array=1-4
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -euo pipefail

: "${TCPCAL:?set TCPCAL to the tcpcal binary}"
: "${TCPCAL_SCENARIO:?set TCPCAL_SCENARIO to the scenario (an absolute path: merge reloads it)}"
: "${TCPCAL_TRIALS:?set TCPCAL_TRIALS to the number of trials of the whole study}"
: "${TCPCAL_SHARDS:?set TCPCAL_SHARDS to the folder of the shard directories}"
: "${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=1-N}"

if [ "${SLURM_ARRAY_TASK_MIN}" != 1 ] || [ "${SLURM_ARRAY_TASK_MAX}" != "${SLURM_ARRAY_TASK_COUNT}" ]; then
    echo "study.sbatch: the array must be 1-N (got ${SLURM_ARRAY_TASK_MIN}-${SLURM_ARRAY_TASK_MAX}," \
        "${SLURM_ARRAY_TASK_COUNT} tasks)" >&2
    exit 2
fi
shard="${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}"
out="${TCPCAL_SHARDS}/${SLURM_ARRAY_TASK_ID}"
echo "shard ${shard} on $(hostname -s), ${SLURM_CPUS_PER_TASK:-1} CPU(s): ${out}"
status=0
"$TCPCAL" run "$TCPCAL_SCENARIO" --trials "$TCPCAL_TRIALS" --quiet \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --shard "$shard" --out "$out" || status=$?
# Exit status 1 is a failed gate on this shard's own share of the trials, which says nothing
# about the whole study (merge evaluates the gates); the shard itself is complete.
if [ "$status" -eq 1 ] && [ -s "${out}/partial.json" ]; then
    echo "shard ${shard}: a gate failed on this shard alone (merge decides); partial.json written"
    status=0
fi
[ "$status" -eq 0 ] || echo "shard ${shard}: tcpcal exited with status ${status}" >&2
exit "$status"
