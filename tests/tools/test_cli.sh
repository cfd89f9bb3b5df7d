#!/usr/bin/env bash
# End-to-end checks of the splatcast CLI: outputs exist and exit codes mean what --help says.
# usage: test_cli.sh SPLATCAST_BINARY SHARED_DATA_DIR WORK_DIR
set -uo pipefail
bin=$1 data=$2 work=$3
# Vulkan runs: lavapipe leaks a few bytes from code unloaded before LeakSanitizer reports (see
# tests/CMakeLists.txt); everything else keeps leak checking.
vk_env=(env "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
rm -rf "$work" && mkdir -p "$work"
source "$(dirname "$0")/checks.sh"

check 0 "help" -- "$bin" --help
contains "make-demo" "help lists commands"
check 2 "no arguments is a usage error" -- "$bin"
check 2 "unknown command" -- "$bin" frobnicate
check 0 "make-demo small" -- "$bin" make-demo -o "$work/m.sca" --gaussians 3000 --components 16 --nodes 150 --kept 300
check 2 "unknown flag" -- "$bin" make-demo -o "$work/x.sca" --gausians 3000
check 2 "out-of-range flag" -- "$bin" make-demo -o "$work/x.sca" --gaussians 10
check 0 "validate a good model" -- "$bin" validate "$work/m.sca"
contains "sha256" "validate prints the content id"
head -c 5000 "$work/m.sca" > "$work/cut.sca"
check 1 "validate a truncated model" -- "$bin" validate "$work/cut.sca"
check 1 "validate a missing file" -- "$bin" validate "$work/none.sca"
check 0 "info" -- "$bin" info "$work/m.sca"
contains "bs_color_index" "info lists tensors"
# Packing: the same model packs to the same bytes in two processes (its content id must survive a
# re-pack; the manifest's metrics map once serialised in hash order), and reads back.
real_avatar="$(dirname "$0")/../../assets/real-avatar.sca"
check 0 "pack" -- "$bin" pack "$real_avatar" "$work/p1.sca"
check 0 "pack again" -- "$bin" pack "$real_avatar" "$work/p2.sca"
check 0 "packing is deterministic" -- cmp "$work/p1.sca" "$work/p2.sca"
check 0 "info on a packed model" -- "$bin" info "$work/p1.sca"
contains "packed      yes" "info says packed"
check 0 "unpack" -- "$bin" pack --unpack "$work/p1.sca" "$work/u.sca"
check 0 "the unpacked model validates" -- "$bin" validate "$work/u.sca"
check 0 "render rest pose" -- "$bin" render "$work/m.sca" -o "$work/rest.png" --width 96 --height 128
test -s "$work/rest.png" || { echo "FAIL: no rest.png"; failures=$((failures + 1)); }
check 0 "render a turntable with a motion" -- "$bin" render "$work/m.sca" --motion wave --turntable 3 -o "$work/tt.png" --width 64 --height 64
test -s "$work/tt_002.png" || { echo "FAIL: no tt_002.png"; failures=$((failures + 1)); }
check 0 "turntable views differ" -- bash -c "! cmp -s '$work/tt_000.png' '$work/tt_001.png'"
check 0 "convert a procedural motion to a track" -- "$bin" convert --motion squat "$work/squat.spt"
check 0 "render a clip of it" -- "$bin" render "$work/m.sca" --pose-file "$work/squat.spt" --frames 3 --step 20 -o "$work/clip.png" --width 64 --height 64 --azimuth 45
test -s "$work/clip_002.png" || { echo "FAIL: no clip_002.png"; failures=$((failures + 1)); }
check 0 "clip frames differ (the pose moves)" -- bash -c "! cmp -s '$work/clip_000.png' '$work/clip_002.png'"
check 2 "a clip and a turntable at once is a usage error" -- "$bin" render "$work/m.sca" --frames 2 --turntable 2 -o "$work/x.png"
check 1 "convert --motion: an unknown motion" -- "$bin" convert --motion moonwalk "$work/x.spt"
check 0 "turntable with the model's size" -- "$bin" render "$work/m.sca" --turntable 2 -o "$work/tm.png"
check 0 "turntable views of the default size differ" -- bash -c "! cmp -s '$work/tm_000.png' '$work/tm_001.png'"
check 2 "render: unknown backend" -- "$bin" render "$work/m.sca" -o "$work/x.png" --backend metal
check 0 "render on vulkan" -- "${vk_env[@]}" "$bin" render "$work/m.sca" --backend vulkan --vk-validation --motion walk --frame 5 -o "$work/vk.png" --width 96 --height 128
check 0 "render on the cpu, same view" -- "$bin" render "$work/m.sca" --backend cpu --motion walk --frame 5 -o "$work/cpu.png" --width 96 --height 128
check 0 "vulkan matches the cpu reference (>= 50 dB)" -- "$bin" compare "$work/vk.png" "$work/cpu.png" --min-psnr 50
check 1 "compare fails below the threshold" -- "$bin" compare "$work/vk.png" "$work/rest.png" --min-psnr 50
check 1 "no Vulkan driver is a clear error" -- "${vk_env[@]}" VK_ICD_FILENAMES=/nonexistent.json VK_DRIVER_FILES=/nonexistent.json "$bin" render "$work/m.sca" --backend vulkan -o "$work/x.png"
contains "no Vulkan driver" "the error says what is missing"
check 0 "vulkan renders a PLY" -- "${vk_env[@]}" "$bin" render "$data/donut_inria.ply" --backend vulkan -o "$work/donut_vk.png" --width 64 --height 64
check 2 "render: bad background" -- "$bin" render "$work/m.sca" -o "$work/x.png" --background 2,0,0
check 0 "convert bvh -> pose track" -- "$bin" convert "$data/walk_120fps.bvh" "$work/walk.spt"
check 0 "render with a pose file" -- "$bin" render "$work/m.sca" --pose-file "$work/walk.spt" --frame 500 -o "$work/walk.png" --width 64 --height 64
check 0 "bvh report" -- "$bin" bvh "$data/mixamo_rig.bvh"
contains "mixamorig:LeftForeArm" "bvh maps the Mixamo forearm"
check 0 "convert ply -> model" -- "$bin" convert "$data/donut_inria.ply" "$work/donut.sca"
check 0 "validate the converted model" -- "$bin" validate "$work/donut.sca"
check 0 "convert model -> ply" -- "$bin" convert "$work/m.sca" "$work/m.ply"
check 0 "render the exported ply" -- "$bin" render "$work/m.ply" -o "$work/mply.png" --width 64 --height 64
check 1 "PlayCanvas PLY is refused" -- "$bin" render "$data/playcanvas_test_compressed64.ply" -o "$work/x.png"
contains "PlayCanvas" "the refusal names the dialect"
check 0 "render LAM head with --dc-is-rgb" -- "$bin" render "$data/lam_head_gaussians.ply" --dc-is-rgb -o "$work/lam.png" --width 64 --height 64
check 2 "convert: unsupported pair" -- "$bin" convert "$work/m.sca" "$work/m.bvh"

# splatcast-train calibration: a real recording's calibration, printed as the trainer reads it.
train=$(dirname "$bin")/splatcast-train
check 0 "train calibration: the pose2sim demo" -- "$train" calibration "$data/pose2sim_demo/Calib.qca.txt"
contains "4 cameras" "the calibration lists its four cameras"
contains "cam04        1088x1920" "with their portrait size"
check 1 "train calibration: a file it does not read" -- "$train" calibration "$work/m.sca"
contains "not a calibration this reads" "the refusal says what it reads"
check 2 "train calibration: a malformed --sizes" -- "$train" calibration "$data/pose2sim_demo/Calib.qca.txt" --sizes 01=big

# splatcast-train import / triangulate / fit: a real recording in, refusals by name.
check 0 "train import: two demo cameras, two frames" -- "$train" import --calibration "$data/pose2sim_demo/Calib.qca.txt" \
  cam01="$data/pose2sim_demo/cam01.mp4" cam02="$data/pose2sim_demo/cam02.mp4" --cameras cam01,cam02 --frames 0:2 --scale 0.1 -o "$work/rec"
contains "2 cameras, 2 frames at 60.00 fps" "import says what it wrote"
contains "cropped by 8 column" "and how it read the 1080-wide videos of a 1088-wide calibration"
check 1 "train import: the folder exists" -- "$train" import --calibration "$data/pose2sim_demo/Calib.qca.txt" --videos "$data/pose2sim_demo" -o "$work/rec"
contains "already exists" "an existing recording is not replaced unasked"
check 2 "train import: no calibration" -- "$train" import --videos "$data/pose2sim_demo" -o "$work/rec2"
check 2 "train import: a malformed --frames" -- "$train" import --calibration "$data/pose2sim_demo/Calib.qca.txt" --videos "$data/pose2sim_demo" --frames 5:2 -o "$work/rec2"
check 1 "train triangulate: no tracks yet" -- "$train" triangulate "$work/rec"
contains "track-recording.mjs" "the refusal says which step comes first"
check 2 "train fit: no recording" -- "$train" fit
check 2 "train fit: a malformed --draw" -- "$train" fit "$work/rec" --draw fifty
check 0 "train import --source: the provenance kept" -- "$train" import --calibration "$data/pose2sim_demo/Calib.qca.txt" \
  cam01="$data/pose2sim_demo/cam01.mp4" --cameras cam01 --frames 0:1 --scale 0.1 -o "$work/rec-src" --source "pose2sim demo, BSD-3-Clause"
if grep -q '"source": "pose2sim demo, BSD-3-Clause"' "$work/rec-src/recording.json"; then echo "ok   recording.json names its source"; else echo "FAIL recording.json names its source"; failures=$((failures + 1)); fi
check 2 "train train: --rigid with --global-pose" -- "$train" train "$work/rec" -o "$work/x.sca" --rigid --global-pose
contains "excludes --local-pose and --global-pose" "the refusal names both"
# splatcast-train import-easymocap: the layout's parts are asked for by name (the importer itself: test_easymocap).
mkdir -p "$work/emc/images/01"
check 1 "train import-easymocap: no masks" -- "$train" import-easymocap "$work/emc" -o "$work/emc-capture"
contains "no mask/ or mask_cihp/ folder" "the refusal names the masks it looked for"
check 2 "train import-easymocap: a malformed --frames" -- "$train" import-easymocap "$work/emc" -o "$work/emc-capture" --frames 3
check 2 "train import-easymocap: no output" -- "$train" import-easymocap "$work/emc"

if [ "$failures" -ne 0 ]; then echo "$failures CLI check(s) failed"; exit 1; fi
echo "all CLI checks passed"
