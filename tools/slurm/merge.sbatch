#!/bin/bash
# Combines the shard folders of hitf_ablation.sbatch into one results folder. Submit it after the
# array, to start when every task has succeeded:
#
#   jid=$(sbatch --parsable tools/slurm/hitf_ablation.sbatch --quick)
#   sbatch --dependency=afterok:${jid%%;*} tools/slurm/merge.sbatch 4
#
# The argument N (optional) is the number of array tasks: the merge fails unless OUT holds exactly
# N shard_* folders. Environment: HITF and OUT as for hitf_ablation.sbatch; MERGED, the merged
# folder (default: OUT/merged).
#SBATCH --job-name=hitf-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=logs/%x_%j.out
set -euo pipefail

die() { echo "merge.sbatch: $*" >&2; exit 2; }

submit_dir=${SLURM_SUBMIT_DIR:-$PWD}
HITF=${HITF:-$submit_dir/build/hitf}
OUT=${OUT:-$submit_dir/out/slurm}
MERGED=${MERGED:-$OUT/merged}
[ -f "$HITF" ] && [ -x "$HITF" ] || die "HITF=$HITF is not an executable file: set HITF to the hitf binary"
[ -d "$OUT" ] || die "OUT=$OUT is not a folder: set OUT to the array's results folder"
[ $# -le 1 ] || die "usage: merge.sbatch [N]"

shopt -s nullglob
shards=("$OUT"/shard_*/)
[ ${#shards[@]} -gt 0 ] || die "no shard_* folders in $OUT"
if [ $# -eq 1 ]; then
  [ "${#shards[@]}" -eq "$1" ] || die "$OUT holds ${#shards[@]} shard folders, not $1"
fi

"$HITF" merge "${shards[@]%/}" --out "$MERGED"
grep -q '"complete": true' "$MERGED/summary.json" || die "$MERGED/summary.json: the shards leave runs of the grid out"
echo "merge.sbatch: ${#shards[@]} shards merged into $MERGED"
