#!/usr/bin/env bash
# Fan-out benchmark: one splatcast-server, one publisher at 60 Hz, one room, and a growing number
# of WebSocket subscribers (splatcast-loadtest), all on this machine. The first phase (1 subscriber)
# is the baseline of the same run. Prints the loadtest's table and the largest phase that held
# p99 capture-to-receipt latency under 50 ms with no drops.
# usage: bench/bench_fanout.sh [SUBSCRIBER_LIST] [SECONDS]   (env BUILD=build/release)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build/release}
LIST=${1:-1,100,250,500,1000,1500,2000}
SECONDS_PER_PHASE=${2:-10}
work=$(mktemp -d)
trap 'kill $(cat "$work/pid" 2>/dev/null) 2>/dev/null || true; rm -rf "$work"' EXIT
mkdir -p build/demo/avatars
if [ -f build/demo/demo.sca ] && [ ! -f build/demo/avatars/demo.sca ]; then ln -f build/demo/demo.sca build/demo/avatars/demo.sca; fi
ulimit -n "$(ulimit -Hn)"
"$BUILD/bin/splatcast-server" --avatars build/demo/avatars --http-port 0 --grpc-port 0 --port-file "$work/ports.json" \
  --log-level warn > "$work/server.log" 2>&1 &
echo $! > "$work/pid"
for _ in $(seq 600); do [ -s "$work/ports.json" ] && break; sleep 0.1; done
[ -s "$work/ports.json" ] || { cat "$work/server.log"; exit 1; }
port=$(sed 's/.*"http_port":\([0-9]*\).*/\1/' "$work/ports.json")
echo "bench_fanout: server pid $(cat "$work/pid") on :$port, $(nproc) cores; phases $LIST, ${SECONDS_PER_PHASE} s each"
"$BUILD/bin/splatcast-loadtest" --server "ws://127.0.0.1:$port" --subscribers "$LIST" --rate 60 \
  --duration "$SECONDS_PER_PHASE" --warmup 2 --json "${JSON_OUT:-build/bench_fanout.json}"
