#!/usr/bin/env bash
# Cluster benchmark: one room spread over two server nodes on NATS vs the same room on one node,
# in the same run. One publisher at 60 Hz on node A; N WebSocket subscribers all on A (the
# baseline), then split between A and B. Prints the loadtest's tables and the bytes each frame
# costs on the NATS link.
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
nats_port=$(free_port)
mon_port=$(free_port)
nats-server -a 127.0.0.1 -p "$nats_port" -m "$mon_port" >"$work/nats.log" 2>&1 &
pids+=($!)
start_node() {  # start_node NAME -> prints the HTTP port
  "$BUILD/bin/splatcast-server" --avatars build/demo/avatars --http-port 0 --grpc-port 0 --port-file "$work/$1.json" \
    --nats "nats://127.0.0.1:$nats_port" --node-id "$1" --log-level warn >"$work/$1.log" 2>&1 &
  echo $! >>"$work/pids"
  for _ in $(seq 600); do
    if [ -s "$work/$1.json" ]; then break; fi
    sleep 0.1
  done
  [ -s "$work/$1.json" ] || { cat "$work/$1.log" >&2; exit 1; }
  sed 's/.*"http_port":\([0-9]*\).*/\1/' "$work/$1.json"
}
a=$(start_node node-a)
b=$(start_node node-b)
while read -r p; do pids+=("$p"); done <"$work/pids"
varz() {
  python3 -c 'import json,sys,urllib.request; v=json.load(urllib.request.urlopen(sys.argv[1])); print(v["in_msgs"], v["in_bytes"])' \
    "http://127.0.0.1:$mon_port/varz"
}
echo "bench_cluster: nats :$nats_port, node-a :$a, node-b :$b, $(nproc) cores; $N subscribers, $SECS s per phase"
for phase in one two; do
  servers="ws://127.0.0.1:$a"
  if [ "$phase" = two ]; then servers="ws://127.0.0.1:$a,ws://127.0.0.1:$b"; fi
  read -r im0 ib0 < <(varz)
  "$BUILD/bin/splatcast-loadtest" --server "$servers" --subscribers "$N" --rate 60 --duration "$SECS" --warmup 2 \
    --room "cluster-$phase" --json "$work/$phase.json" | sed -n '/^| nodes/,/^$/p'
  read -r im1 ib1 < <(varz)
  python3 - "$work/$phase.json" "cluster-$phase-0-$N" "$im0" "$ib0" "$im1" "$ib1" <<'PY'
import json, sys
result = json.load(open(sys.argv[1]))["phases"][0]
subject = f"splatcast.room.{sys.argv[2]}.frames"
im0, ib0, im1, ib1 = map(int, sys.argv[3:])
payload = result["bus_payload_bytes_per_frame"]
if payload:
    # NATS's text protocol around each frame: "PUB <subject> <size>\r\n<payload>\r\n" into the
    # NATS server, "MSG <subject> <sid> <size>\r\n<payload>\r\n" out to each node watching.
    pub = len(f"PUB {subject} {round(payload)}\r\n") + payload + 2
    msg = len(f"MSG {subject} 1 {round(payload)}\r\n") + payload + 2
    print(f"  NATS link per frame: {payload:.0f} payload bytes; {pub:.0f} bytes in (PUB), {msg:.0f} bytes out to each watching node (MSG)")
print(f"  nats-server counted {im1 - im0} messages in, {(ib1 - ib0) / max(1, im1 - im0):.0f} payload bytes each (frames, events, heartbeats)")
PY
done
