#!/usr/bin/env bash
# The pose2sim demo recording (../shared/data/pose2sim_demo) → an avatar, every step timed:
# import (decode, undistort, resize, one clock) → track (MediaPipe Pose in headless Chromium) →
# fit (triangulate, left/right repair, skeleton, inverse kinematics, capture with masks) → train
# on three cameras and the first 80 frames → evaluate on the fourth camera and the last 20.
#   usage: scripts/real-avatar.sh   (make real-avatar; REAL_DIR, REAL_PRESET, REAL_MODEL override)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${REAL_DIR:-build/pose2sim}
preset=${REAL_PRESET:-tiny}
tracker=${REAL_MODEL:-full}
data=${SPLATCAST_SHARED_DATA:-../shared/data}/pose2sim_demo
train=build/release/bin/splatcast-train
mkdir -p "$dir"
declare -a steps times
step() {  # step NAME COMMAND...: runs it, keeps its time
  local name=$1; shift
  echo "== $name: $*"
  local t0=$(date +%s%N)
  "$@"
  steps+=("$name"); times+=("$(( ($(date +%s%N) - t0) / 1000000 ))")
}
step import "$train" import --calibration "$data/Calib.qca.txt" --videos "$data" -o "$dir/recording" --scale 0.5 --force
step track node scripts/track-recording.mjs "$dir/recording" --model "$tracker"
step fit "$train" fit "$dir/recording" -o "$dir/capture" --scale 0.5 --held-out-cameras cam04 --held-out-frames 20 --force \
  --draw "50:$dir/fit-frame50.png"
step "train ($preset)" "$train" train "$dir/capture" -o "$dir/avatar-$preset.sca" --preset "$preset" --eval "$dir/eval-$preset" \
  --log "$dir/train-$preset.csv"
echo
printf '%-22s %10s\n' step seconds
for i in "${!steps[@]}"; do printf '%-22s %10s\n' "${steps[$i]}" "$(awk -v ms="${times[$i]}" 'BEGIN { printf "%.1f", ms / 1000 }')"; done
echo "(on $(nproc) cores; the avatar: $dir/avatar-$preset.sca, its held-out views: $dir/eval-$preset/)"
