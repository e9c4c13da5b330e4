"""Probe: does this host pause its CPUs? Run it before trusting a latency figure.

One process per CPU, pinned there, does nothing but ``time.sleep(0.001)`` and records
every gap longer than ``--gap-ms`` between consecutive wake-ups. No project code runs, so
any long gap is the machine's (on a VM: the hypervisor not running the vCPU; the guest
sees no steal time and no CPU use). ``late_5ms_pct`` is the share of moments at which a
deadline would be woken more than 5 ms late: ``sum(max(0, gap - 5 ms)) / duration``, the
floor for any paced loop's share of late wake-ups on this machine at this time.

    .venv/bin/python -m bench.host_pauses [--duration 20] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import time

Gap = tuple[float, float]
"""(monotonic time the gap began, its length in seconds)."""


def probe(cpu: int, duration_s: float, gap_s: float) -> list[Gap]:
    os.sched_setaffinity(0, {cpu})
    gaps: list[Gap] = []
    last = time.monotonic()
    end = last + duration_s
    while last < end:
        time.sleep(0.001)
        now = time.monotonic()
        if now - last > gap_s:
            gaps.append((last, now - last))
        last = now
    return gaps


def summary(gaps: list[Gap], duration_s: float) -> dict[str, float]:
    lengths = sorted(g for _, g in gaps)
    return {
        "gaps_over_5ms": float(sum(g > 0.005 for g in lengths)),
        "gaps_over_20ms": float(sum(g > 0.020 for g in lengths)),
        "max_gap_ms": 1000 * lengths[-1] if lengths else 0.0,
        "lost_ms_per_s": 1000 * sum(lengths) / duration_s,
        "late_5ms_pct": 100 * sum(max(0.0, g - 0.005) for g in lengths) / duration_s,
    }


def main(duration_s: float, gap_ms: float) -> dict[str, dict[str, float]]:
    cpus = sorted(os.sched_getaffinity(0))
    with multiprocessing.Pool(len(cpus)) as pool:
        results = pool.starmap(probe, [(cpu, duration_s, gap_ms / 1000) for cpu in cpus])
    return {f"cpu{cpu}": summary(gaps, duration_s) for cpu, gaps in zip(cpus, results, strict=True)}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="seconds to probe")
    parser.add_argument("--gap-ms", type=float, default=3.0, help="record gaps longer than this")
    parser.add_argument("--json", help="also write the results to this file")
    args = parser.parse_args()
    text = json.dumps(main(args.duration, args.gap_ms), indent=2)
    print(text)
    if args.json:
        with open(args.json, "w") as handle:
            handle.write(text + "\n")
