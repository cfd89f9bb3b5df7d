#!/usr/bin/env bash
# Cluster benchmark: one room spread over two server nodes on NATS vs the same room on one node,
# in the same run. One publisher at 60 Hz on node A; N WebSocket subscribers all on A (the
# baseline), then split between A and B. Prints the loadtest's tables, with the bus payload bytes
# per message, and the NATS server's own byte counts per message (its monitoring endpoint).
# usage: bench/bench_cluster.sh [SUBSCRIBERS] [SECONDS]   (env BUILD=build/release)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build/release}
N=${1:-400}
SECS=${2:-10}
work=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"' EXIT
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
mkdir -p build/demo/avatars
if [ -f build/demo/demo.sca ] && [ ! -f build/demo/avatars/demo.sca ]; then ln -f build/demo/demo.sca build/demo/avatars/demo.sca; fi
ulimit -n "$(ulimit -Hn)"
nats_port=$(free_port) mon_port=$(free_port)
nats-server -a 127.0.0.1 -p "$nats_port" -m "$mon_port" >"$work/nats.log" 2>&1 &
pids+=($!)
start_node() {  # start_node NAME
  "$BUILD/server/splatcast-server" --avatars build/demo/avatars --http-port 0 --grpc-port 0 --port-file "$work/$1.json" \
    --nats "nats://127.0.0.1:$nats_port" --node-id "$1" --log-level warn >"$work/$1.log" 2>&1 &
  pids+=($!)
  for _ in $(seq 600); do [ -s "$work/$1.json" ] && break; sleep 0.1; done
  [ -s "$work/$1.json" ] || { cat "$work/$1.log"; exit 1; }
  sed 's/.*"http_port":\([0-9]*\).*/\1/' "$work/$1.json"
}
a=$(start_node node-a)
b=$(start_node node-b)
varz() { python3 -c 'import json,sys,urllib.request; v=json.load(urllib.request.urlopen(sys.argv[1])); print(v["in_msgs"], v["in_bytes"], v["out_msgs"], v["out_bytes"])' "http://127.0.0.1:$mon_port/varz"; }
echo "bench_cluster: nats :$nats_port, node-a :$a, node-b :$b, $(nproc) cores; $N subscribers, $SECS s per phase"
for phase in one two; do
  servers="ws://127.0.0.1:$a"
  [ "$phase" = two ] && servers="ws://127.0.0.1:$a,ws://127.0.0.1:$b"
  read -r im0 ib0 om0 ob0 < <(varz)
  "$BUILD/tools/splatcast-loadtest" --server "$servers" --subscribers "$N" --rate 60 --duration "$SECS" --warmup 2 \
    --room "cluster-$phase" --json "$work/$phase.json" | sed -n '/^| nodes/,/^$/p'
  read -r im1 ib1 om1 ob1 < <(varz)
  python3 - "$im0" "$ib0" "$om0" "$ob0" "$im1" "$ib1" "$om1" "$ob1" <<'PY'
import sys
im0, ib0, om0, ob0, im1, ib1, om1, ob1 = map(int, sys.argv[1:])
msgs = im1 - im0
print(f"  NATS server: {msgs} messages in, {om1 - om0} out; payload {((ib1 - ib0) / msgs) if msgs else 0:.0f} bytes per message in")
PY
done
