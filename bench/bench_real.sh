#!/usr/bin/env bash
# The real avatar and its two baselines (issue 24), trained in one run on the same capture with the
# same budget: the method (local blendshapes, G = 256, B = 16, local pose inputs), (a) no
# pose-dependent correctives (--rigid: the rigid skinned Gaussians) and (b) the global-16 variant
# (one MLP, B = 16, the whole pose). Metrics of the exported f16 model through the CPU reference:
# the full image on the capture's white background and the subject's pixels alone, on the held-out
# camera and the held-out frames. Prints a Markdown table. Every row refines the training frames'
# poses (the trainer's default on a fitted capture); the held-out camera is evaluated on the refined
# training poses, the held-out frames on the fit's. Row method-fitted is the method without it.
# Every row trains on a random background colour (the trainer's default on a fitted capture: the
# targets recomposited from the masks); row method-fixed-bg is the method on the capture's white.
#
#   bench/bench_real.sh [CAPTURE]    (make bench-real)
#   env: PRESET (default small), ROWS (default "method rigid global16"; also method-fitted, method-fixed-bg), OUT (default build/real),
#   ITER1/ITER2 (override the preset's schedule for every row), TRAIN_FLAGS (more train flags for
#   every row, e.g. TRAIN_FLAGS="--lambda-corrective 3")
# Without CAPTURE/capture.json it runs scripts/real-avatar.sh's import, track and fit first.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${SPLATCAST_BUILD:-build/release}
TRAIN="$BUILD/bin/splatcast-train"
CAPTURE=${1:-build/pose2sim/capture}
PRESET=${PRESET:-small}
ROWS=${ROWS:-method rigid global16}
OUT=${OUT:-build/real}
schedule=()
[ -n "${ITER1:-}" ] && schedule+=(--iterations "$ITER1")
[ -n "${ITER2:-}" ] && schedule+=(--stage2 "$ITER2")
# shellcheck disable=SC2206
[ -n "${TRAIN_FLAGS:-}" ] && schedule+=($TRAIN_FLAGS)
if [ ! -f "$CAPTURE/capture.json" ]; then
  echo "bench_real: no capture at $CAPTURE; running the pipeline (import, track, fit) first" >&2
  REAL_DIR=$(dirname "$CAPTURE") REAL_STEPS="import track fit" bash scripts/real-avatar.sh >&2
fi
mkdir -p "$OUT"

rows=()
run() {  # name [train flags]
  local name=$1 dir="$OUT/$1"
  shift
  mkdir -p "$dir"
  echo "bench_real: $name ($*), preset $PRESET${schedule[*]:+ ${schedule[*]}}" >&2
  local start end
  start=$(date +%s)
  "$TRAIN" train "$CAPTURE" -o "$dir/model.sca" --preset "$PRESET" "${schedule[@]}" "$@" \
    --log "$dir/run.csv" --plot "$dir/curves.png" --eval "$dir/eval" --poses-out "$dir/poses.spt" > "$dir/eval.txt" 2> "$dir/train.log"
  end=$(date +%s)
  # "held-out cameras: PSNR X dB  SSIM Y  subject PSNR Z dB  subject SSIM W  (N views)"
  local cam pose size
  cam=$(grep 'held-out cameras' "$dir/eval.txt" | awk '{print $4 " | " $7 " | " $10 " | " $14}')
  pose=$(grep 'held-out poses' "$dir/eval.txt" | awk '{print $4 " | " $7 " | " $10 " | " $14}')
  size=$(awk "BEGIN {printf \"%.2f\", $(stat -c %s "$dir/model.sca") / 1e6}")
  rows+=("| $name | $cam | $pose | $size | $((end - start)) |")
}

for row in $ROWS; do
  case $row in
    method) run method ;;
    method-fitted) run method-fitted --no-refine-poses ;;
    method-fixed-bg) run method-fixed-bg --fixed-background ;;
    rigid) run rigid --rigid ;;
    global16) run global16 --components 1 --features 16 --global-pose ;;
    *) echo "bench_real: unknown row '$row' (method, method-fitted, method-fixed-bg, rigid, global16)" >&2; exit 2 ;;
  esac
done

echo
echo "The real avatar and its baselines on $CAPTURE ($PRESET preset${schedule[*]:+ ${schedule[*]}}, $(nproc) cores):"
echo
echo "| variant | held-out camera PSNR | SSIM | subject PSNR | subject SSIM | held-out frames PSNR | SSIM | subject PSNR | subject SSIM | model MB | train s |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
printf '%s\n' "${rows[@]}"
