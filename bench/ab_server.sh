#!/usr/bin/env bash
# Interleaved rounds of two or more splatcast-server builds under one load: each round runs every
# build once, in turn, pinned to core 0 with splatcast-loadtest on core 1, and prints a line per
# build and phase with the server's CPU per delivered frame (process_cpu_seconds_total over the
# delivered frames). On a VM whose speed drifts over minutes, builds compared round by round are
# compared on the same machine; bench_server.sh's medians then give the figures beside nats-server.
# usage: bench/ab_server.sh ROUNDS NAME=SERVER_BIN [NAME=SERVER_BIN ...] -- [loadtest args ...]
#        (env SECS=6: measured seconds per phase; SERVER_ARGS: more flags for every server;
#         LOADGEN: the generator, default build/release/bin/splatcast-loadtest)
# e.g.:  bench/ab_server.sh 6 before=/tmp/old-server after=build/release/bin/splatcast-server -- \
#          --workload broadcast --subscribers 1000,2000
set -uo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 3 ] || { sed -n '2,12p' "$0"; exit 2; }
rounds=$1; shift
builds=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do builds+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
[ ${#builds[@]} -ge 1 ] || { echo "ab_server: name at least one NAME=SERVER_BIN"; exit 2; }
loadgen=${LOADGEN:-build/release/bin/splatcast-loadtest}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p build/demo/avatars
[ -n "$(ls build/demo/avatars/*.sca 2>/dev/null)" ] || build/release/bin/splatcast make-demo -o build/demo/avatars/demo.sca >/dev/null
ulimit -n "$(ulimit -Hn)"
for round in $(seq "$rounds"); do
  for build in "${builds[@]}"; do
    name=${build%%=*}; bin=${build#*=}
    rm -f "$work/ports.json"
    # shellcheck disable=SC2086
    taskset -c 0 "$bin" --avatars build/demo/avatars --http-port 0 --grpc-port 0 --port-file "$work/ports.json" \
      --log-level warn ${SERVER_ARGS:-} >"$work/server.log" 2>&1 &
    pid=$!
    for _ in $(seq 100); do [ -s "$work/ports.json" ] && break; sleep 0.1; done
    port=$(sed 's/.*"http_port":\([0-9]*\).*/\1/' "$work/ports.json")
    if ! taskset -c 1 "$loadgen" --server "ws://127.0.0.1:$port" --rate 60 --duration "${SECS:-6}" --warmup 2 \
        --json "$work/round.json" "$@" >"$work/round.txt" 2>&1; then
      cat "$work/round.txt"; kill "$pid"; exit 1
    fi
    kill "$pid"; wait "$pid" 2>/dev/null
    python3 - "$name" "$round" "$work/round.json" <<'PY'
import json, sys
name, round_, path = sys.argv[1:]
for ph in json.load(open(path))["phases"]:
    fps, cores = ph["frames_per_second"], ph["server_cores"]
    us = cores * 1e6 / fps if fps and cores is not None else float("nan")
    print(f"{name:>10} round {round_}: {ph['phase']:>8}  delivered {fps:9.0f} / {ph['expected_frames'] / ph['seconds']:.0f}"
          f"  p50 {ph['p50_ms']:8.1f}  p99 {ph['p99_ms']:8.1f} ms  server {cores:.2f}  loadgen {ph['loadgen_cores']:.2f} cores"
          f"  {us:5.2f} us/frame", flush=True)
PY
  done
done
