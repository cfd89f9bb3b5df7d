#!/usr/bin/env bash
# The sensitivity study the paper leaves open (its N_G, N_B, N_P were chosen without one): on the
# small budget, sweep the kept blendshape rows K (1% .. 100% of the Gaussians), the number of local
# components G and the blendshape size B, one knob at a time around G = 256, B = 16, K = 10%, every
# point with the same data, seed and iterations. Per point: PSNR on held-out poses (full image and
# subject) and on held-out cameras, and the exported model's MB. Writes build/sweep/sweep.csv, plots
# it to build/sweep/sweep.png (splatcast-train plot-sweep) and prints a Markdown table.
#
#   bench/bench_sweep.sh [CAPTURE] [STAGE1_ITERATIONS] [STAGE2_ITERATIONS]
#   env: PRESET (default small), GAUSSIANS (default 20000, the small preset's), OUT (default build/sweep)
# A capture this writes is the studio preset at 128 x 171 with 200 + 40 frames (a few minutes).
# A point already trained in OUT (its eval.txt exists) is not trained again.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${SPLATCAST_BUILD:-build/release}
TRAIN="$BUILD/bin/splatcast-train"
CAPTURE=${1:-build/sweep/capture}
ITER1=${2:-1500}
ITER2=${3:-500}
PRESET=${PRESET:-small}
OUT=${OUT:-build/sweep}
mkdir -p "$OUT"
if [ ! -f "$CAPTURE/capture.json" ]; then
  echo "bench_sweep: writing the studio synthetic capture (128 x 171) to $CAPTURE" >&2
  "$TRAIN" synth --preset studio --width 128 --height 171 --frames 200 --held-out-frames 40 -o "$CAPTURE" >&2
fi
N=${GAUSSIANS:-20000}

csv="$OUT/sweep.csv"
echo "sweep,value,components,features,kept_rows,psnr_pose,subject_pose,psnr_camera,subject_camera,model_mb,train_s" > "$csv"
point() {  # sweep value G B K
  local sweep=$1 value=$2 g=$3 b=$4 k=$5 dir="$OUT/G$3_B$4_K$5"
  mkdir -p "$dir"
  if [ ! -s "$dir/eval.txt" ]; then
    echo "bench_sweep: G=$g B=$b K=$k, $ITER1 + $ITER2 iterations" >&2
    local start end
    start=$(date +%s)
    "$TRAIN" train "$CAPTURE" -o "$dir/model.sca" --preset "$PRESET" --gaussians "$N" --components "$g" --features "$b" --keep "$k" \
      --iterations "$ITER1" --stage2 "$ITER2" --global-pose --eval "$dir/eval" > "$dir/eval.txt.part" 2> "$dir/train.log"
    end=$(date +%s)
    echo "train_seconds $((end - start))" >> "$dir/eval.txt.part"
    mv "$dir/eval.txt.part" "$dir/eval.txt"
  fi
  local pose cam size secs
  pose=$(grep 'held-out poses' "$dir/eval.txt" | awk '{print $4 "," $10}')
  cam=$(grep 'held-out cameras' "$dir/eval.txt" | awk '{print $4 "," $10}')
  secs=$(awk '/train_seconds/ {print $2}' "$dir/eval.txt")
  size=$(awk "BEGIN {printf \"%.3f\", $(stat -c %s "$dir/model.sca") / 1e6}")
  echo "$sweep,$value,$g,$b,$k,$pose,$cam,$size,$secs" >> "$csv"
}

# K as a share of the Gaussians (0 = keep every row).
for pct in 1 2 5 10 20 50 100; do
  k=$((N * pct / 100)); [ "$pct" = 100 ] && k=0
  point K "$pct" 256 16 "$k"
done
for g in 64 128 256 512; do point G "$g" "$g" 16 $((N / 10)); done
for b in 8 16 32; do point B "$b" 256 "$b" $((N / 10)); done

"$TRAIN" plot-sweep "$csv" -o "$OUT/sweep.png"
echo
echo "Sweeps on $CAPTURE ($PRESET model, $N Gaussians, $ITER1 + $ITER2 iterations per point, $(nproc) cores; around G = 256, B = 16, K = 10%):"
echo
echo "| sweep | value | G | B | kept rows | held-out poses PSNR | subject PSNR | held-out cameras PSNR | subject PSNR | model MB | train s |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
tail -n +2 "$csv" | awk -F, '{printf "| %s | %s%s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", $1, $2, ($1 == "K" ? "%" : ""), $3, $4, ($5 == 0 ? "all" : $5), $6, $7, $8, $9, $10, $11}'
