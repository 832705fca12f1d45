#!/bin/bash
# One shard of the ablation grid per array task; the shards' folders are combined by merge.sbatch.
#
#   mkdir -p logs
#   sbatch [--array=1-N] [--cpus-per-task=C] tools/slurm/hitf_ablation.sbatch [ABLATION OPTIONS...]
#
# Environment (sbatch passes the submitting shell's environment to the job):
#   HITF  the hitf binary (default: build/hitf in the folder sbatch was run from)
#   OUT   the results folder; task K writes OUT/shard_K (default: out/slurm in that folder)
# Both must be on a file system that every node sees. The options after the script name go to
# `hitf ablation` unchanged (--quick, --configs, --users, --perception, ...); --shard, --jobs and
# --out are set here. The array must be a plain range (1-N, optionally with %LIMIT).
#SBATCH --job-name=hitf-ablation
#SBATCH --array=1-4
#SBATCH --cpus-per-task=4
#SBATCH --output=logs/%x_%A_%a.out
set -euo pipefail

die() { echo "hitf_ablation.sbatch: $*" >&2; exit 2; }

[ -n "${SLURM_ARRAY_TASK_ID:-}" ] || die "not a job array task: submit with sbatch --array=1-N"
min=${SLURM_ARRAY_TASK_MIN:?} max=${SLURM_ARRAY_TASK_MAX:?} count=${SLURM_ARRAY_TASK_COUNT:?}
[ "$count" -eq $((max - min + 1)) ] ||
  die "--array must be a plain range such as 1-$count (got $count tasks from $min to $max): task ID runs shard ID-$min+1 of $count"

submit_dir=${SLURM_SUBMIT_DIR:-$PWD}
HITF=${HITF:-$submit_dir/build/hitf}
OUT=${OUT:-$submit_dir/out/slurm}
[ -f "$HITF" ] && [ -x "$HITF" ] || die "HITF=$HITF is not an executable file: set HITF to the hitf binary (export HITF=/path/to/build/hitf before sbatch)"
[ -n "$OUT" ] || die "OUT is empty: set OUT to the results folder"
mkdir -p "$OUT" || die "cannot create OUT=$OUT"
[ -w "$OUT" ] || die "OUT=$OUT is not writable"

jobs=${SLURM_CPUS_PER_TASK:-1}
shard_out="$OUT/shard_$SLURM_ARRAY_TASK_ID"
echo "hitf_ablation.sbatch: job ${SLURM_ARRAY_JOB_ID:-?} task $SLURM_ARRAY_TASK_ID (shard $((SLURM_ARRAY_TASK_ID - min + 1))/$count)" \
     "on $(hostname -s), $jobs workers, into $shard_out"
exec "$HITF" ablation --shard env --jobs "$jobs" --out "$shard_out" "$@"
