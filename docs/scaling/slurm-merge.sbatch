#!/bin/bash
# The merge of the N shards of slurm-similarity.sbatch into $WORK/result
# (dissimilarity.npy, dissimilarity.csv, similarity.json), submitted with
# --dependency=afterok on the array job. It reads only the shard folders;
# it refuses a missing, duplicate or foreign shard, naming it.
#
# Environment: SHARDS (N), WORK, CQHB (default: cqhb on PATH).
#
#SBATCH --job-name=cqhb-similarity-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --time=00:30:00
#SBATCH --output=cqhb-similarity-merge-%j.log
set -euo pipefail
: "${SHARDS:?SHARDS: the number of shards N}"
: "${WORK:?WORK: the shared work folder}"
CQHB=${CQHB:-cqhb}
shards=()
for ((i = 0; i < SHARDS; i++)); do
    shards+=("$WORK/shards/$i")
done
exec "$CQHB" similarity --merge "${shards[@]}" --out "$WORK/result"
