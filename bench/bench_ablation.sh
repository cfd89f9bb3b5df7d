#!/usr/bin/env bash
# The paper's ablation on our synthetic capture: local blendshapes (G = 256, B = 16) against one
# global MLP with feature size 16 and 64, each pruned (K rows kept per attribute) and unpruned,
# every row trained with the same budget (iterations, model size, data), evaluated on held-out
# cameras and held-out poses with the exported f16 model. Prints a Markdown table.
#
#   bench/bench_ablation.sh [CAPTURE] [STAGE1_ITERATIONS] [STAGE2_ITERATIONS] [KEEP]
#   env: PRESET (the training budget's model, default small), SYNTH_PRESET (global or studio, for a
#   capture this writes), ROWS (which variants, default the six above; local-pose-pruned and -unpruned
#   are the local rows with --local-pose, the trainer's default since issue 24 — the other rows pass
#   --global-pose, the whole pose to every MLP, as their published figures had it), OUT (default
#   build/ablation), e.g.
#   PRESET=medium SYNTH_PRESET=studio bench/bench_ablation.sh build/studio/capture 9000 3000 6000
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${SPLATCAST_BUILD:-build/release}
TRAIN="$BUILD/bin/splatcast-train"
CAPTURE=${1:-build/ablation/capture}
ITER1=${2:-3000}
ITER2=${3:-1000}
KEEP=${4:-2000}
PRESET=${PRESET:-small}
SYNTH_PRESET=${SYNTH_PRESET:-global}
OUT=${OUT:-build/ablation}
ROWS=${ROWS:-local-pruned local-unpruned global16-pruned global16-unpruned global64-pruned global64-unpruned}
mkdir -p "$OUT"
if [ ! -f "$CAPTURE/capture.json" ]; then
  echo "bench_ablation: writing the $SYNTH_PRESET synthetic capture to $CAPTURE" >&2
  "$TRAIN" synth --preset "$SYNTH_PRESET" -o "$CAPTURE" >&2
fi

rows=()
run() {  # name components features keep [extra train flags]
  local name=$1 g=$2 b=$3 k=$4 dir="$OUT/$1"
  shift 4
  mkdir -p "$dir"
  echo "bench_ablation: $name (G=$g, B=$b, keep=$k), $ITER1 + $ITER2 iterations" >&2
  local start end
  start=$(date +%s)
  "$TRAIN" train "$CAPTURE" -o "$dir/model.sca" --preset "$PRESET" --components "$g" --features "$b" --keep "$k" \
    --iterations "$ITER1" --stage2 "$ITER2" "$@" --log "$dir/run.csv" --plot "$dir/curves.png" --eval "$dir/eval" > "$dir/eval.txt" 2> "$dir/train.log"
  end=$(date +%s)
  local cam pose size decode
  cam=$(grep 'held-out cameras' "$dir/eval.txt" | awk '{print $4 " | " $7 " | " $10}')
  pose=$(grep 'held-out poses' "$dir/eval.txt" | awk '{print $4 " | " $7 " | " $10}')
  decode=$(grep 'decode:' "$dir/eval.txt" | awk '{print $2}')
  size=$(awk "BEGIN {printf \"%.2f\", $(stat -c %s "$dir/model.sca") / 1e6}")
  rows+=("| $name | $g | $b | $([ "$k" = 0 ] && echo all || echo "$k") | $cam | $pose | $size | $decode | $((end - start)) |")
}

for row in $ROWS; do
  case $row in
    local-pruned) run local-pruned 256 16 "$KEEP" --global-pose ;;
    local-unpruned) run local-unpruned 256 16 0 --global-pose ;;
    local-pose-pruned) run local-pose-pruned 256 16 "$KEEP" --local-pose ;;
    local-pose-unpruned) run local-pose-unpruned 256 16 0 --local-pose ;;
    global16-pruned) run global16-pruned 1 16 "$KEEP" --global-pose ;;
    global16-unpruned) run global16-unpruned 1 16 0 --global-pose ;;
    global64-pruned) run global64-pruned 1 64 "$KEEP" --global-pose ;;
    global64-unpruned) run global64-unpruned 1 64 0 --global-pose ;;
    *) echo "bench_ablation: unknown row '$row'" >&2; exit 2 ;;
  esac
done

echo
echo "Ablation on $CAPTURE ($PRESET model, $ITER1 + $ITER2 iterations per row, $(nproc) cores):"
echo
echo "| variant | G | B | kept rows | held-out cameras PSNR | SSIM | subject PSNR | held-out poses PSNR | SSIM | subject PSNR | model MB | decode ms | train s |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
printf '%s\n' "${rows[@]}"
