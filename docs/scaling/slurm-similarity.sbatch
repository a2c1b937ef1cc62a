#!/bin/bash
# cqhb similarity as a Slurm job array: task I of the array computes shard
# I/N (0-based, SLURM_ARRAY_TASK_ID as Slurm numbers it with --array=0-N-1)
# into $WORK/shards/I. Submit, then merge once every task has succeeded:
#
#   jid=$(sbatch --parsable --array=0-99 --export=ALL,MESHES=meshes.txt,WORK=/shared/sim \
#         docs/scaling/slurm-similarity.sbatch)
#   sbatch --dependency=afterok:$jid --export=ALL,SHARDS=100,WORK=/shared/sim \
#         docs/scaling/slurm-merge.sbatch
#
# Environment:
#   MESHES     a file listing the mesh files, one per line (no whitespace in
#              the paths), the same file for every task
#   WORK       a folder every node sees: WORK/cache holds the eigenbases
#              (shared by the tasks), WORK/shards/I each task's result
#   LANDMARKS  optional: a file listing one landmark file per mesh, in the
#              order of MESHES (without it, the automatic matcher's pairs)
#   ARGS       optional: more flags, the same for every task, e.g.
#              "--landmarks-one-based --points 25"
#   CQHB       the cqhb binary (default: cqhb on PATH)
#
# A task that fails, times out or is preempted can be requeued
# (sbatch --requeue, scontrol requeue): with the same --out it resumes from
# the pairs it had finished (the journal beside its folder).
#
#SBATCH --job-name=cqhb-similarity
#SBATCH --array=0-99
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=32
#SBATCH --mem=16G
#SBATCH --time=12:00:00
#SBATCH --requeue
#SBATCH --output=cqhb-similarity-%A_%a.log
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=0-N-1)}"
: "${MESHES:?MESHES: the file listing the meshes}"
: "${WORK:?WORK: the shared work folder}"
CQHB=${CQHB:-cqhb}
SHARDS=${SHARDS:-$SLURM_ARRAY_TASK_COUNT}
mapfile -t meshes < "$MESHES"
landmarks=()
if [[ -n "${LANDMARKS:-}" ]]; then
    mapfile -t landmarks < "$LANDMARKS"
    landmarks=(--landmarks "${landmarks[@]}")
fi
# shellcheck disable=SC2086 # ARGS is a list of flags
exec "$CQHB" similarity "${meshes[@]}" "${landmarks[@]}" ${ARGS:-} --quiet \
    --cache "$WORK/cache" \
    --shard "$SLURM_ARRAY_TASK_ID/$SHARDS" \
    --out "$WORK/shards/$SLURM_ARRAY_TASK_ID"
