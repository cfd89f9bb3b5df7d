#!/usr/bin/env bash
# End-to-end checks of the streaming tools against a real server: splatcast token, splatcast-publish
# (WebSocket and the gRPC Publish RPC), splatcast-client (download, cache, render) and
# splatcast-loadtest, and a publisher and viewer moving between two NATS-joined nodes, with exit codes.
# usage: test_tools.sh BIN_DIR WORK_DIR TEST_DATA   (BIN_DIR: the build's bin/, where every program lies)
set -uo pipefail
bin=$1 work=$2 data=$3
rm -rf "$work" && mkdir -p "$work/avatars"
source "$(dirname "$0")/checks.sh"
server=$bin/splatcast-server
cli=$bin/splatcast
start_server() {  # start_server NAME args...
  local name=$1; shift
  rm -f "$work/$name.ports"
  "$server" --avatars "$work/avatars" --http-port 0 --grpc-port 0 --port-file "$work/$name.ports" "$@" >"$work/$name.log" 2>&1 &
  echo $! >"$work/$name.pid"
  for _ in $(seq 300); do [ -s "$work/$name.ports" ] && break; sleep 0.1; done
  http=$(sed 's/.*"http_port":\([0-9]*\).*/\1/' "$work/$name.ports")
  grpc=$(sed 's/.*"grpc_port":\([0-9]*\).*/\1/' "$work/$name.ports")
}
stop_server() { kill -TERM "$(cat "$work/$1.pid")" 2>/dev/null; wait "$(cat "$work/$1.pid")" 2>/dev/null; }
trap 'for p in "$work"/*.pid; do kill -9 "$(cat "$p")" 2>/dev/null; done' EXIT

check 0 "every program has --help" -- bash -c "$server --help && $bin/splatcast-publish --help && $bin/splatcast-loadtest --help && $bin/splatcast-client --help && $cli token --help"
check 2 "server: unknown flag is bad usage" -- "$server" --no-such-flag
check 1 "server: open mode refuses a public bind" -- "$server" --avatars "$work/avatars" --bind 0.0.0.0
check 2 "publish: --server is required" -- "$bin/splatcast-publish" --room r
check 1 "token: no secret" -- env -u SPLATCAST_TOKEN_SECRET "$cli" token --room r --identity i
check 2 "publish: --stream applies to recordings" -- "$bin/splatcast-publish" --server ws://127.0.0.1:1 --room r --motion walk --stream 3
check 2 "publish: a bad vmc:// port" -- "$bin/splatcast-publish" --server ws://127.0.0.1:1 --room r --source vmc://127.0.0.1:99999
check 0 "publish: the built-in expression map is valid JSON" -- bash -c "$bin/splatcast-publish --print-expression-map | python3 -m json.tool"
check 0 "recording: a complete file" -- "$cli" recording "$(dirname "$0")/../fuzz/corpus/recording/complete.scr"
check 0 "recording: a torn file says where it stops" -- bash -c "$cli recording $(dirname "$0")/../fuzz/corpus/recording/torn.scr | grep -q 'cut short: stopped at byte'"
check 1 "recording: not a recording" -- "$cli" recording "$data/../fuzz/corpus/vmc/map.json"
check 2 "token: unknown grant" -- env SPLATCAST_TOKEN_SECRET=0123456789abcdef0123 "$cli" token --room r --identity i --grants admin

"$cli" make-demo --gaussians 3000 --components 16 --nodes 150 --kept 300 -o "$work/avatars/small.sca" >/dev/null 2>&1
start_server open --rooms demo,load-0-2,load-1-5,load-0-r0,load-0-r1
check 0 "publish over WebSocket for 2 s" -- "$bin/splatcast-publish" --server "ws://127.0.0.1:$http" --room demo --motion wave --rate 30 --duration 2
check 0 "publish over the gRPC Publish RPC" -- "$bin/splatcast-publish" --server "grpc://127.0.0.1:$grpc" --room demo --source "$data/amass_tiny.npz" --rate 30 --duration 1
check 1 "publish into a room that does not exist" -- "$bin/splatcast-publish" --server "ws://127.0.0.1:$http" --room nosuch --duration 1

# A viewer while a publisher runs: the model is downloaded once, then served from the cache.
"$bin/splatcast-publish" --server "ws://127.0.0.1:$http" --room demo --motion walk --rate 30 --duration 30 >"$work/pub.log" 2>&1 &
pub=$!
check 0 "client renders 3 frames (CPU) and downloads the model" -- "$bin/splatcast-client" --server "ws://127.0.0.1:$http" --room demo --frames 3 --backend cpu --width 128 --height 128 --cache "$work/cache" -o "$work/view/f.png"
contains "downloaded" "the first client run downloads the model"
[ -f "$work/view/f_0002.png" ] || { echo "FAIL: no f_0002.png"; failures=$((failures + 1)); }
check 0 "client again: model from the cache, video output" -- "$bin/splatcast-client" --server "ws://127.0.0.1:$http" --room demo --frames 2 --backend cpu --width 64 --height 64 --cache "$work/cache" -o "$work/view/v.y4m"
contains "from the cache" "the second client run uses the cache"
head -c 9 "$work/view/v.y4m" | grep -q YUV4MPEG2 || { echo "FAIL: v.y4m is not a Y4M video"; failures=$((failures + 1)); }
# A corrupted cache entry is noticed and fetched again.
for f in "$work"/cache/*.sca; do printf 'x' | dd of="$f" bs=1 seek=1000 conv=notrunc 2>/dev/null; done
check 0 "client refetches a damaged cache entry" -- "$bin/splatcast-client" --server "ws://127.0.0.1:$http" --room demo --frames 1 --backend cpu --width 64 --height 64 --cache "$work/cache" -o "$work/view/g.png"
contains "fetching again" "a damaged cache entry is noticed"
kill "$pub" 2>/dev/null; wait "$pub" 2>/dev/null

check 0 "loadtest: 5 subscribers, 1 s" -- "$bin/splatcast-loadtest" --server "ws://127.0.0.1:$http" --room load --subscribers 2,5 --duration 1 --warmup 0.5 --json "$work/load.json"
# Whether a phase "held" depends on the machine's load; that frames were delivered does not.
python3 - "$work/load.json" <<'PY' && echo "ok:   loadtest wrote both phases with frames delivered" || { echo "FAIL: loadtest JSON"; cat "$work/load.json"; failures=$((failures + 1)); }
import json, sys
phases = json.load(open(sys.argv[1]))["phases"]
assert [p["subscribers"] for p in phases] == [2, 5], phases
assert all(p["delivered_frames"] > 0 and p["closed"] == 0 for p in phases), phases
PY
check 0 "loadtest: 2 rooms of 3, everyone publishing" -- "$bin/splatcast-loadtest" --server "ws://127.0.0.1:$http" --room load --workload rooms --rooms 2 --participants 3 --duration 1 --warmup 0.5 --json "$work/rooms.json"
python3 - "$work/rooms.json" <<'PY' && echo "ok:   rooms workload: 6 connections, each seeing the other two" || { echo "FAIL: rooms JSON"; cat "$work/rooms.json"; failures=$((failures + 1)); }
import json, sys
p = json.load(open(sys.argv[1]))["phases"][0]
assert p["connections"] == 6 and p["streams"] == 6, p
assert p["expected_frames"] == 6 * 2 * 60, p  # 6 participants x 2 other streams x 60 Hz x 1 s
assert p["delivered_frames"] > 0 and p["closed"] == 0, p
PY
stop_server open

# With a secret: a token from `splatcast token` is accepted, a missing one refused.
printf 'tools-test-secret-0123456789' >"$work/secret"
start_server auth --secret-file "$work/secret"
tok=$("$cli" token --room demo --identity studio --grants publish,subscribe --ttl 5m --secret-file "$work/secret")
check 0 "publish with a token" -- "$bin/splatcast-publish" --server "ws://127.0.0.1:$http" --room demo --duration 1 --token "$tok"
check 1 "publish without a token is refused" -- "$bin/splatcast-publish" --server "ws://127.0.0.1:$http" --room demo --duration 1
contains "401" "the refusal says 401"
stop_server auth

# Two nodes on NATS: a publisher and a viewer given both, node A killed under them.
nats_port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
nats-server -a 127.0.0.1 -p "$nats_port" >"$work/nats.log" 2>&1 &
echo $! >"$work/nats.pid"
sleep 0.5
start_server node-a --nats "nats://127.0.0.1:$nats_port" --node-id node-a
a=$http
start_server node-b --nats "nats://127.0.0.1:$nats_port" --node-id node-b
b=$http
"$bin/splatcast-publish" --server "ws://127.0.0.1:$a,ws://127.0.0.1:$b" --room fo --rate 50 --duration 7 >"$work/fo-pub.log" 2>&1 &
fo_pub=$!
"$bin/splatcast-client" --server "ws://127.0.0.1:$a,ws://127.0.0.1:$b" --room fo --frames 0 --duration 5 --cache "$work/cache" >"$work/fo-client.log" 2>&1 &
fo_client=$!
sleep 2
kill -9 "$(cat "$work/node-a.pid")"
wait "$fo_client"; client_rc=$?
wait "$fo_pub"; pub_rc=$?
if [ "$client_rc" -eq 0 ] && grep -q "1 reconnects" "$work/fo-client.log" && [ "$pub_rc" -eq 0 ] && grep -q "publishing again" "$work/fo-pub.log"; then
  echo "ok:   publisher and viewer move to node B when node A is killed"
else
  echo "FAIL: failover (client exit $client_rc, publisher exit $pub_rc)"; tail -5 "$work/fo-client.log" "$work/fo-pub.log"; failures=$((failures + 1))
fi
frames=$(sed -n 's/^splatcast-client: \([0-9]*\) frames.*/\1/p' "$work/fo-client.log")
if [ "${frames:-0}" -ge 100 ]; then echo "ok:   the viewer kept receiving across the move ($frames frames)"; else echo "FAIL: only ${frames:-0} frames across the move"; failures=$((failures + 1)); fi
stop_server node-b
kill "$(cat "$work/nats.pid")" 2>/dev/null

if [ "$failures" -ne 0 ]; then echo "$failures check(s) failed"; exit 1; fi
echo "all tool checks passed"
