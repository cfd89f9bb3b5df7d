#!/usr/bin/env bash
# The soak, long: 10 minutes (or $1 seconds) of mixed load on one ASan+UBSan splatcast-server —
# publishers on both transports, 200 viewers, joins and leaves, stalled readers, garbage, a model
# request flood, SIGHUP reloads — with the server's RSS sampled every second. `make test` runs the
# same program for 60 s (ctest `soak` in the asan build). Prints a table; exits 1 on a finding.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_TOTAL="${1:-600}"
make build-asan > /dev/null
exec build/asan/tests/splatcast-soak --server build/asan/bin/splatcast-server --work build/asan/soak-long \
  --seconds "$SECONDS_TOTAL" --warmup 30 --viewers "${VIEWERS:-200}" --rate "${RATE:-30}"
