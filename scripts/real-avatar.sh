#!/usr/bin/env bash
# The pose2sim demo recording (../shared/data/pose2sim_demo) → an avatar, every step timed:
# import (decode, undistort, resize, one clock) → track (MediaPipe Pose in headless Chromium) →
# fit (triangulate, left/right repair, skeleton, inverse kinematics, capture with masks) → train
# on three cameras and the first 80 frames → evaluate on the fourth camera and the last 20.
#   usage: scripts/real-avatar.sh   (make real-avatar)
#   env: REAL_DIR (default build/pose2sim), REAL_PRESET (default small), REAL_MODEL (the tracker:
#   heavy, full or lite, default heavy — about 2.3x full's time, for a steadier fit), REAL_STEPS
#   (default "import track fit train"), REAL_INSTALL=1: copy the avatar and the subject's motion
#   into assets/ (real-avatar.sca, real-avatar-motion.spt)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${REAL_DIR:-build/pose2sim}
preset=${REAL_PRESET:-small}
steps_wanted=${REAL_STEPS:-import track fit train}
tracker=${REAL_MODEL:-heavy}
data=${SPLATCAST_SHARED_DATA:-../shared/data}/pose2sim_demo
train=build/release/bin/splatcast-train
mkdir -p "$dir"
declare -a steps times
source="pose2sim Demo_SinglePerson (perfanalytics/pose2sim @ f7b39c74: Pose2Sim/Demo_SinglePerson videos and calibration), BSD-3-Clause, Copyright (c) 2022 perfanalytics"
step() {  # step NAME COMMAND...: runs it (when REAL_STEPS names it), keeps its time
  local name=$1; shift
  case " $steps_wanted " in *" ${name%% *} "*) ;; *) return 0 ;; esac
  echo "== $name: $*"
  local t0=$(date +%s%N)
  "$@"
  steps+=("$name"); times+=("$(( ($(date +%s%N) - t0) / 1000000 ))")
}
step import "$train" import --calibration "$data/Calib.qca.txt" --videos "$data" -o "$dir/recording" --scale 0.5 --force --name pose2sim-demo \
  --source "$source"
step track node scripts/track-recording.mjs "$dir/recording" --model "$tracker"
step fit "$train" fit "$dir/recording" -o "$dir/capture" --scale 0.5 --held-out-cameras cam04 --held-out-frames 20 --force \
  --draw "50:$dir/fit-frame50.png" --motion "$dir/motion.spt"
step "train ($preset)" "$train" train "$dir/capture" -o "$dir/avatar-$preset.sca" --preset "$preset" --eval "$dir/eval-$preset" \
  --log "$dir/train-$preset.csv" --poses-out "$dir/poses-$preset.spt"
if [ "${REAL_INSTALL:-0}" = 1 ]; then
  cp "$dir/avatar-$preset.sca" assets/real-avatar.sca
  cp "$dir/motion.spt" assets/real-avatar-motion.spt
  echo "installed assets/real-avatar.sca and assets/real-avatar-motion.spt"
fi
echo
printf '%-22s %10s\n' step seconds
for i in "${!steps[@]}"; do printf '%-22s %10s\n' "${steps[$i]}" "$(awk -v ms="${times[$i]}" 'BEGIN { printf "%.1f", ms / 1000 }')"; done
echo "(on $(nproc) cores; the avatar: $dir/avatar-$preset.sca, its held-out views: $dir/eval-$preset/)"
