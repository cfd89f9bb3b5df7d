"""The median over bench_server.sh's rounds, per workload and phase, as one table."""
import json
import os
import statistics
import sys

work, runs = sys.argv[1], int(sys.argv[2])


def load(name):
    out = []
    for r in range(1, runs + 1):
        with open(f"{work}/{name}-{r}.json") as f:
            out.append(json.load(f)["phases"])
    return out


def med(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else float("nan")


rows = []
for name, label in [("base-broadcast", "baseline server: broadcast, batches on"),
                    ("base-loadgen-broadcast", "Splatcast broadcast, batches on, older load generator"),
                    ("broadcast", "Splatcast broadcast, batches on"),
                    ("broadcast-nobatch", "Splatcast broadcast, batches off"), ("nats", "nats-server (yardstick)"),
                    ("base-rooms", "baseline server: rooms x 4, batches on"),
                    ("base-loadgen-rooms", "Splatcast rooms x 4, batches on, older load generator"), ("rooms", "Splatcast rooms x 4, batches on"),
                    ("rooms-coalesce", "Splatcast rooms x 4, batches on, --coalesce-ms window"),
                    ("base-rooms-window", "baseline server: rooms x 4, batches on, --fanout-window-ms window"),
                    ("base-loadgen-rooms-window", "Splatcast rooms x 4, --fanout-window-ms window, older load generator"),
                    ("rooms-window", "Splatcast rooms x 4, batches on, --fanout-window-ms window"),
                    ("rooms-nobatch", "Splatcast rooms x 4, batches off"), ("mixed", "Splatcast mixed")]:
    if not os.path.exists(f"{work}/{name}-1.json"):
        continue  # a workload this run left out
    rounds = load(name)
    for i, phase in enumerate(rounds[0]):
        ps = [r[i] for r in rounds]
        held = sum(1 for p in ps if p["p99_ms"] < 50 and p.get("gaps", 0) == 0 and (p.get("server_drops") or 0) == 0
                   and p["frames_per_second"] >= 0.99 * (p.get("expected_frames", 0) / p.get("seconds", 1) if "expected_frames" in p else p["expected"]))
        rows.append((label, phase.get("phase", phase.get("subscribers")), phase.get("connections", phase.get("subscribers")),
                     med([p["frames_per_second"] for p in ps]),
                     med([p.get("expected_frames", 0) / p["seconds"] if "expected_frames" in p else p["expected"] for p in ps]),
                     med([p["p50_ms"] for p in ps]), med([p["p99_ms"] for p in ps]), med([p["p999_ms"] for p in ps]),
                     med([p["gaps"] for p in ps]), med([p.get("server_cores") for p in ps]), med([p.get("loadgen_cores") for p in ps]),
                     med([p.get("heap_kb_per_connection") or p.get("kb_per_connection") for p in ps]), f"{held}/{len(ps)}",
                     med([1e6 * p["server_cores"] / p["frames_per_second"] if p.get("server_cores") and p["frames_per_second"] else None
                          for p in ps]),
                     sum(1 for p in ps if p.get("loadgen_saturated") or p.get("saturated")),
                     med([1e6 * p["loadgen_cores"] / p["frames_per_second"] if p.get("loadgen_cores") and p["frames_per_second"] else None
                          for p in ps])))

print(f"\nMedian of {runs} rounds (held: rounds with p99 < 50 ms, no gaps, no drops, >= 99% delivered; saturated: rounds where"
      " the generator and the server together used the machine)\n")
print("| workload | phase | connections | delivered frames/s | expected | p50 ms | p99 ms | p99.9 ms | gaps | server cores |"
      " loadgen cores | server CPU µs per delivered frame | loadgen CPU µs per delivered frame | KB/connection (heap; nats-server: RSS) |"
      " held | saturated |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for r in rows:
    print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:.0f} | {r[4]:.0f} | {r[5]:.2f} | {r[6]:.2f} | {r[7]:.2f} | {r[8]:.0f} | {r[9]:.2f} |"
          f" {r[10]:.2f} | {r[13]:.1f} | {r[15]:.1f} | {r[11]:.1f} | {r[12]} | {r[14]} |")
