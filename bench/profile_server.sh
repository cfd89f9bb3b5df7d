#!/usr/bin/env bash
# A CPU profile of splatcast-server under load (the README's perf tables): the server pinned to
# core 0, splatcast-loadtest on core 1, `perf record -g` on the server for 4 s of the measured
# phase, then its shares by binary and its top symbols.
# usage: bench/profile_server.sh [SERVER_BIN] [loadtest args…]   (default: the release server,
#        --workload broadcast --subscribers 1000; env BUILD=build/release OUT=build/profile)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build/release}
OUT=${OUT:-build/profile}
server=${1:-$BUILD/bin/splatcast-server}
shift || true
[ $# -gt 0 ] || set -- --workload broadcast --subscribers 1000
command -v perf >/dev/null || { echo "profile_server: needs perf (apt-get install linux-perf)"; exit 1; }
mkdir -p "$OUT" build/demo/avatars
[ -n "$(ls build/demo/avatars/*.sca 2>/dev/null)" ] || "$BUILD/bin/splatcast" make-demo -o build/demo/avatars/demo.sca >/dev/null
ports="$OUT/ports.json"
rm -f "$ports"
taskset -c 0 "$server" --avatars build/demo/avatars --http-port 0 --grpc-port 0 --port-file "$ports" --log-level warn >"$OUT/server.log" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
for _ in $(seq 100); do [ -s "$ports" ] && break; sleep 0.1; done
port=$(sed 's/.*"http_port":\([0-9]*\).*/\1/' "$ports")
taskset -c 1 "$BUILD/bin/splatcast-loadtest" --server "ws://127.0.0.1:$port" --rate 60 --duration 8 --warmup 2 "$@" >"$OUT/loadtest.txt" 2>&1 &
load=$!
sleep 5
perf record -F 2000 -g -p "$pid" -o "$OUT/perf.data" -- sleep 4 >/dev/null 2>&1
wait "$load"
grep -E '^\|' "$OUT/loadtest.txt"
echo; echo "share of the server's CPU by binary:"
perf report -i "$OUT/perf.data" --no-children --sort dso --stdio 2>/dev/null | grep -E '^ +[0-9]' | head -8
echo; echo "top symbols:"
perf report -i "$OUT/perf.data" --no-children --sort dso,symbol --stdio -g none 2>/dev/null | grep -E '^ +[0-9]' | cut -c1-150 | head -25
