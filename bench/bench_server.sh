#!/usr/bin/env bash
# Server load benchmark (make bench-server): the three splatcast-loadtest workloads against one
# splatcast-server, and nats-server fanning out the same frame bytes on the same schedule
# (bench_nats_fanout) as the yardstick, all on this machine with the load generator beside the
# server. RUNS rounds (default 3), the workloads interleaved in each, then the median of the rounds
# per phase. Batches on (clients accept ServerMessage.batch) and off in the same round.
# usage: bench/bench_server.sh   (env BUILD=build/release RUNS=3 SECS=10 BROADCAST=1,1000,1500,2000
#                                 ROOMS=125,250,375 MIXED=200 NATS=1000,1500,2000
#                                 WORKLOADS=broadcast,broadcast-nobatch,nats,rooms,rooms-window,rooms-nobatch,mixed
#                                 (also rooms-coalesce) COALESCE=8 WINDOW=8
#                                 BASELINE=path/to/an/older/splatcast-server PIN=0)
# rooms-coalesce: the rooms workload on a server run with --coalesce-ms $COALESCE (a window per viewer);
# rooms-window: the same with --fanout-window-ms $WINDOW (a window per I/O thread).
# LOADGEN_BASELINE=path/to/an/older/splatcast-loadtest: the broadcast, rooms and rooms-window
# workloads also run with that load generator in every round (rows "older load generator"), to
# compare the generators' own CPU.
# BASELINE: that server too runs the broadcast, rooms and rooms-window workloads in every round (rows "baseline").
# PIN=1: each server (ours, the baseline, nats-server) on core 0 and the load generator on core 1
# (taskset), so the split of the machine is explicit; PIN=0 leaves both to the scheduler.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build/release}
RUNS=${RUNS:-3}
SECS=${SECS:-10}
BROADCAST=${BROADCAST:-1,1000,1500,2000}
ROOMS=${ROOMS:-125,250,375}
MIXED=${MIXED:-200}
NATS=${NATS:-1000,1500,2000}
WORKLOADS=${WORKLOADS:-broadcast,broadcast-nobatch,nats,rooms,rooms-window,rooms-nobatch,mixed}
BASELINE=${BASELINE:-}
COALESCE=${COALESCE:-8}
WINDOW=${WINDOW:-8}
LOADGEN_BASELINE=${LOADGEN_BASELINE:-}
PIN=${PIN:-0}
server_cpu=(); loadgen_cpu=()
if [ "$PIN" = 1 ]; then server_cpu=(taskset -c 0); loadgen_cpu=(taskset -c 1); fi
wants() { [[ ",$WORKLOADS," == *",$1,"* ]]; }
work=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"' EXIT
mkdir -p build/demo/avatars
if [ -f build/demo/demo.sca ] && [ ! -f build/demo/avatars/demo.sca ]; then ln -f build/demo/demo.sca build/demo/avatars/demo.sca; fi
[ -n "$(ls build/demo/avatars/*.sca 2>/dev/null)" ] || "$BUILD/bin/splatcast" make-demo -o build/demo/avatars/demo.sca >/dev/null
ulimit -n "$(ulimit -Hn)"
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

# A fresh server per workload, so one workload's memory and state do not carry into the next.
splatcast() {  # splatcast OUT.json loadtest-args...   (env SERVER_BIN: the server to run; SERVER_ARGS: more flags for it; LOADGEN_BIN: the generator)
  local out=$1; shift
  rm -f "$work/ports.json"
  # shellcheck disable=SC2086
  "${server_cpu[@]}" "${SERVER_BIN:-$BUILD/bin/splatcast-server}" --avatars build/demo/avatars --http-port 0 --grpc-port 0 --port-file "$work/ports.json" \
    --log-level warn ${SERVER_ARGS:-} >"$work/server.log" 2>&1 &
  local pid=$!
  pids+=("$pid")
  for _ in $(seq 600); do [ -s "$work/ports.json" ] && break; sleep 0.1; done
  local port
  port=$(sed 's/.*"http_port":\([0-9]*\).*/\1/' "$work/ports.json")
  "${loadgen_cpu[@]}" "${LOADGEN_BIN:-$BUILD/bin/splatcast-loadtest}" --server "ws://127.0.0.1:$port" --rate 60 --duration "$SECS" --warmup 2 --json "$out" "$@" \
    >"$out.txt" 2>&1 || { cat "$out.txt"; exit 1; }
  kill "$pid"; wait "$pid" 2>/dev/null || true
}
yardstick() {  # yardstick OUT.json
  local port
  port=$(free_port)
  "${server_cpu[@]}" nats-server -a 127.0.0.1 -p "$port" >"$work/nats.log" 2>&1 &
  local pid=$!
  pids+=("$pid")
  sleep 0.5
  "${loadgen_cpu[@]}" "$BUILD/bench/bench_nats_fanout" --nats "nats://127.0.0.1:$port" --server-pid "$pid" --subscribers "$NATS" --rate 60 \
    --duration "$SECS" --warmup 2 --json "$1" >"$1.txt" 2>&1 || { cat "$1.txt"; exit 1; }
  kill "$pid"; wait "$pid" 2>/dev/null || true
}

echo "bench_server: $(nproc) cores, $RUNS rounds, ${SECS} s per phase; workloads $WORKLOADS; broadcast $BROADCAST, rooms $ROOMS x 4, mixed $MIXED x 4 + 2 x 1 -> 200, nats-server $NATS; pinned: $PIN${BASELINE:+; baseline $BASELINE}${LOADGEN_BASELINE:+; older load generator $LOADGEN_BASELINE}; coalescing window $COALESCE ms, fan-out window $WINDOW ms"
for run in $(seq "$RUNS"); do
  echo "round $run/$RUNS"
  if [ -n "$BASELINE" ] && wants broadcast; then SERVER_BIN=$BASELINE splatcast "$work/base-broadcast-$run.json" --workload broadcast --subscribers "$BROADCAST"; fi
  if [ -n "$LOADGEN_BASELINE" ] && wants broadcast; then LOADGEN_BIN=$LOADGEN_BASELINE splatcast "$work/base-loadgen-broadcast-$run.json" --workload broadcast --subscribers "$BROADCAST"; fi
  if wants broadcast; then splatcast "$work/broadcast-$run.json" --workload broadcast --subscribers "$BROADCAST"; fi
  if wants broadcast-nobatch; then splatcast "$work/broadcast-nobatch-$run.json" --workload broadcast --subscribers "$BROADCAST" --batches off; fi
  if wants nats; then yardstick "$work/nats-$run.json"; fi
  if [ -n "$BASELINE" ] && wants rooms; then SERVER_BIN=$BASELINE splatcast "$work/base-rooms-$run.json" --workload rooms --rooms "$ROOMS" --participants 4; fi
  if wants rooms; then splatcast "$work/rooms-$run.json" --workload rooms --rooms "$ROOMS" --participants 4; fi
  if [ -n "$LOADGEN_BASELINE" ] && wants rooms; then LOADGEN_BIN=$LOADGEN_BASELINE splatcast "$work/base-loadgen-rooms-$run.json" --workload rooms --rooms "$ROOMS" --participants 4; fi
  if wants rooms-coalesce; then SERVER_ARGS="--coalesce-ms $COALESCE" splatcast "$work/rooms-coalesce-$run.json" --workload rooms --rooms "$ROOMS" --participants 4; fi
  if [ -n "$BASELINE" ] && wants rooms-window; then SERVER_BIN=$BASELINE SERVER_ARGS="--fanout-window-ms $WINDOW" splatcast "$work/base-rooms-window-$run.json" --workload rooms --rooms "$ROOMS" --participants 4; fi
  if [ -n "$LOADGEN_BASELINE" ] && wants rooms-window; then LOADGEN_BIN=$LOADGEN_BASELINE SERVER_ARGS="--fanout-window-ms $WINDOW" splatcast "$work/base-loadgen-rooms-window-$run.json" --workload rooms --rooms "$ROOMS" --participants 4; fi
  if wants rooms-window; then SERVER_ARGS="--fanout-window-ms $WINDOW" splatcast "$work/rooms-window-$run.json" --workload rooms --rooms "$ROOMS" --participants 4; fi
  if wants rooms-nobatch; then splatcast "$work/rooms-nobatch-$run.json" --workload rooms --rooms "$ROOMS" --participants 4 --batches off; fi
  if wants mixed; then splatcast "$work/mixed-$run.json" --workload mixed --rooms "$MIXED" --participants 4 --audience-rooms 2 --audience 200; fi
done
echo
echo "The last round's tables:"
for f in base-broadcast base-loadgen-broadcast broadcast broadcast-nobatch nats base-rooms base-loadgen-rooms rooms rooms-coalesce base-rooms-window base-loadgen-rooms-window rooms-window rooms-nobatch mixed; do
  [ -f "$work/$f-$RUNS.json.txt" ] || continue
  echo; echo "### $f"; grep -E '^\||largest|no phase|saturated' "$work/$f-$RUNS.json.txt"
done
python3 bench/bench_server_median.py "$work" "$RUNS"
