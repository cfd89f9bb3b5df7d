#!/usr/bin/env bash
# Server load benchmark (make bench-server): the three splatcast-loadtest workloads against one
# splatcast-server, and nats-server fanning out the same frame bytes on the same schedule
# (bench_nats_fanout) as the yardstick, all on this machine with the load generator beside the
# server. RUNS rounds (default 3), the workloads interleaved in each, then the median of the rounds
# per phase. Batches on (clients accept ServerMessage.batch) and off in the same round.
# usage: bench/bench_server.sh   (env BUILD=build/release RUNS=3 SECS=10 BROADCAST=1,1000,1500,2000
#                                 ROOMS=125,250,375 MIXED=200 NATS=1000,1500,2000)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build/release}
RUNS=${RUNS:-3}
SECS=${SECS:-10}
BROADCAST=${BROADCAST:-1,1000,1500,2000}
ROOMS=${ROOMS:-125,250,375}
MIXED=${MIXED:-200}
NATS=${NATS:-1000,1500,2000}
work=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"' EXIT
mkdir -p build/demo/avatars
if [ -f build/demo/demo.sca ] && [ ! -f build/demo/avatars/demo.sca ]; then ln -f build/demo/demo.sca build/demo/avatars/demo.sca; fi
[ -n "$(ls build/demo/avatars/*.sca 2>/dev/null)" ] || "$BUILD/bin/splatcast" make-demo -o build/demo/avatars/demo.sca >/dev/null
ulimit -n "$(ulimit -Hn)"
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

# A fresh server per workload, so one workload's memory and state do not carry into the next.
splatcast() {  # splatcast OUT.json loadtest-args...
  local out=$1; shift
  rm -f "$work/ports.json"
  "$BUILD/bin/splatcast-server" --avatars build/demo/avatars --http-port 0 --grpc-port 0 --port-file "$work/ports.json" \
    --log-level warn >"$work/server.log" 2>&1 &
  local pid=$!
  pids+=("$pid")
  for _ in $(seq 600); do [ -s "$work/ports.json" ] && break; sleep 0.1; done
  local port
  port=$(sed 's/.*"http_port":\([0-9]*\).*/\1/' "$work/ports.json")
  "$BUILD/bin/splatcast-loadtest" --server "ws://127.0.0.1:$port" --rate 60 --duration "$SECS" --warmup 2 --json "$out" "$@" \
    >"$out.txt" 2>&1 || { cat "$out.txt"; exit 1; }
  kill "$pid"; wait "$pid" 2>/dev/null || true
}
yardstick() {  # yardstick OUT.json
  local port
  port=$(free_port)
  nats-server -a 127.0.0.1 -p "$port" >"$work/nats.log" 2>&1 &
  local pid=$!
  pids+=("$pid")
  sleep 0.5
  "$BUILD/bench/bench_nats_fanout" --nats "nats://127.0.0.1:$port" --server-pid "$pid" --subscribers "$NATS" --rate 60 \
    --duration "$SECS" --warmup 2 --json "$1" >"$1.txt" 2>&1 || { cat "$1.txt"; exit 1; }
  kill "$pid"; wait "$pid" 2>/dev/null || true
}

echo "bench_server: $(nproc) cores, $RUNS rounds, ${SECS} s per phase; broadcast $BROADCAST, rooms $ROOMS x 4, mixed $MIXED x 4 + 2 x 1 -> 200, nats-server $NATS"
for run in $(seq "$RUNS"); do
  echo "round $run/$RUNS"
  splatcast "$work/broadcast-$run.json" --workload broadcast --subscribers "$BROADCAST"
  splatcast "$work/broadcast-nobatch-$run.json" --workload broadcast --subscribers "$BROADCAST" --batches off
  yardstick "$work/nats-$run.json"
  splatcast "$work/rooms-$run.json" --workload rooms --rooms "$ROOMS" --participants 4
  splatcast "$work/rooms-nobatch-$run.json" --workload rooms --rooms "$ROOMS" --participants 4 --batches off
  splatcast "$work/mixed-$run.json" --workload mixed --rooms "$MIXED" --participants 4 --audience-rooms 2 --audience 200
done
echo
echo "The last round's tables:"
for f in broadcast broadcast-nobatch nats rooms rooms-nobatch mixed; do
  echo; echo "### $f"; grep -E '^\||largest|no phase|saturated' "$work/$f-$RUNS.json.txt"
done
python3 bench/bench_server_median.py "$work" "$RUNS"
