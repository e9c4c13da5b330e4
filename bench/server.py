"""Benchmark: the supervisor's step log, API latency and stream fan-out while a trial runs.

1. Step logging: rows shaped like a real trial's (every neuron's activity) submitted to
   ``StepWriter`` as fast as possible into a real SQLite file; sustained = rows committed
   per second including the final commit.
2. Under load: a real ``grasper serve`` process (subprocess, loopback) runs a paced trial
   (``--rig virtual``: virtual firmwares on pseudo-terminals in the rig's process;
   ``--rig hardware``: the server's hardware rig on the ports of ``grasper virtual-rig
   --world sim`` run as a separate process, as real boards would be; or the sim rig in
   real time) while 20 HTTP clients poll ``GET /trials`` (each every ``--poll-interval``)
   and 20 WebSocket clients follow the trial's stream. Reported: the p50/p99 latency of the
   polls, whether every subscriber received every logged step in order, and the control
   loop's period error (lateness of each step's wake-up after its deadline, from the pacer).
   The same pacer with nothing to do runs beside it in a process of its own: the machine's
   own scheduling jitter during the load (before it, alone, too).

3. ``--hostile`` (instead of 1 and 2): two paced trials one after the other on one server,
   the first alone, the second beside ``bench.hostile_clients`` (oversized, chunked,
   largest-accepted and stalled uploads from a process of their own): the loop's overruns
   and period error side by side, and how the hostile requests were answered.

    .venv/bin/python -m bench.server [--rig virtual|sim] [--duration 30] [--json out.json]
    .venv/bin/python -m bench.server --hostile [--rig virtual|hardware] [--duration 20]
"""

from __future__ import annotations

import argparse
import asyncio
import http.client
import json
import multiprocessing
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import websockets

from bench import hostile_clients
from controllers import GrasperController
from harness.server_process import ServerProcess
from server.pacing import DeadlinePacer
from server.step_writer import StepWriter
from server.steps import STEP_COLUMNS
from server.trial_store import TrialStore

CLIENTS = 20
SUBSCRIBERS = 20
NEURONS = len(GrasperController.load().activities)
"""Activities per logged step: every neuron of the shipped controller."""


def _row(seq: int) -> tuple[Any, ...]:
    values: dict[str, Any] = {c: 0.001 * seq + i for i, c in enumerate(STEP_COLUMNS)}
    values.update(
        seq=seq,
        t=0.1 * seq,
        phase=1 + seq % 8,
        overrun=0,
        activities=[((seq * 7 + k) % 100) / 100 for k in range(NEURONS)],
    )
    return tuple(values[c] for c in STEP_COLUMNS)


def bench_logging(rows: int, repeats: int) -> dict[str, Any]:
    rates = []
    prepared = [_row(i) for i in range(rows)]
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "bench.sqlite"
            store = TrialStore(path)
            trial = store.create("sim", {})
            writer = StepWriter(path)
            t0 = time.perf_counter()
            for row in prepared:
                writer.submit(trial.id, row)
            writer.sync(120)
            elapsed = time.perf_counter() - t0
            writer.close()
            assert store.step_count(trial.id) == rows
            store.close()
            rates.append(rows / elapsed)
    return {
        "rows": rows,
        "repeats": repeats,
        "median_steps_per_s": statistics.median(rates),
        "rates": rates,
    }


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def bench_floor(duration: float) -> dict[str, Any]:
    """The same ``DeadlinePacer`` at 0.1 s with nothing to do: this machine's own jitter."""

    async def run() -> DeadlinePacer:
        pacer = DeadlinePacer(0.1)
        end = time.monotonic() + duration
        while time.monotonic() < end:
            await pacer.wait()
        return pacer

    pacer = asyncio.run(run())
    return {
        "steps": len(pacer.errors_s),
        "p50_period_error_ms": pacer.error_ms(0.5),
        "p99_period_error_ms": pacer.error_ms(0.99),
        "max_period_error_ms": pacer.error_ms(1.0),
        "overruns": pacer.overruns,
    }


def _floor_process(duration: float, results: multiprocessing.Queue[dict[str, Any]]) -> None:
    results.put(bench_floor(duration))


def start_virtual_rig() -> tuple[subprocess.Popen[str], dict[str, str]]:
    """``grasper virtual-rig --world sim`` in its own process, as a stand-in for real boards."""
    proc = subprocess.Popen(
        [sys.executable, "-c", "from cli.main import app; app()", "virtual-rig", "--world", "sim"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    ports: dict[str, str] = json.loads(proc.stdout.readline())
    return proc, ports


def _poll(port: int, stop: threading.Event, interval: float, latencies: list[float]) -> None:
    """One polling client: a keep-alive connection, ``GET /trials`` every ``interval``."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    while not stop.is_set():
        t0 = time.perf_counter()
        conn.request("GET", "/trials?limit=20")
        response = conn.getresponse()
        response.read()
        latencies.append(time.perf_counter() - t0)
        if response.status != 200:
            raise RuntimeError(f"GET /trials answered {response.status}")
        stop.wait(max(0.0, interval - (time.perf_counter() - t0)))
    conn.close()


async def _subscribe(url: str) -> list[int]:
    seqs: list[int] = []
    async with websockets.connect(url, max_size=2**24) as ws:
        async for text in ws:
            msg = json.loads(text)
            if msg["type"] == "step":
                seqs.append(msg["step"]["seq"])
            elif msg["type"] == "steps":
                seqs.extend(s["seq"] for s in msg["steps"])
            elif msg["type"] == "end":
                break
    return seqs


def _subscribers(url: str, count: int, results: multiprocessing.Queue[list[list[int]]]) -> None:
    """The WebSocket clients, in a process of their own (their JSON parsing is not timed)."""

    async def run() -> list[list[int]]:
        return list(await asyncio.gather(*(_subscribe(url) for _ in range(count))))

    results.put(asyncio.run(run()))


def start_server(rig: str) -> tuple[ServerProcess, subprocess.Popen[str] | None]:
    """A ``grasper serve`` of ``rig``; for the hardware rig, on ``grasper virtual-rig``."""
    tmp = Path(tempfile.mkdtemp())
    firmwares: subprocess.Popen[str] | None = None
    if rig == "hardware":
        firmwares, ports = start_virtual_rig()
        args: tuple[str, ...] = ("--rig", "hardware", "--gantry", ports["gantry"],
                                 "--regulator", ports["regulator"])  # fmt: skip
    else:
        args = ("--rig", rig) if rig != "sim" else ()
    try:
        return ServerProcess(tmp / "bench.sqlite", *args).start(), firmwares
    except BaseException:
        stop_firmwares(firmwares)
        raise


def stop_firmwares(firmwares: subprocess.Popen[str] | None) -> None:
    if firmwares is not None:
        firmwares.terminate()
        firmwares.wait(10)


def bench_under_load(rig: str, duration: float, interval: float) -> dict[str, Any]:
    server, firmwares = start_server(rig)
    try:
        with server.client() as client:
            body = {"rig": rig, "realtime": True, "options": {"max_duration_s": duration + 60}}
            created = client.post("/trials", json=body)
            created.raise_for_status()
            trial_id = created.json()["id"]
            results: multiprocessing.Queue[list[list[int]]] = multiprocessing.Queue()
            stream = f"{server.ws_url}/trials/{trial_id}/stream"
            subscribers = multiprocessing.Process(
                target=_subscribers, args=(stream, SUBSCRIBERS, results)
            )
            subscribers.start()
            floor_results: multiprocessing.Queue[dict[str, Any]] = multiprocessing.Queue()
            floor = multiprocessing.Process(target=_floor_process, args=(duration, floor_results))
            floor.start()
            stop = threading.Event()
            latencies: list[float] = []
            pollers = [
                threading.Thread(target=_poll, args=(server.port, stop, interval, latencies))
                for _ in range(CLIENTS)
            ]
            for poller in pollers:
                poller.start()
            time.sleep(duration)
            stop.set()
            for poller in pollers:
                poller.join()
            trial = client.post(f"/trials/{trial_id}/abort").json()
            received = results.get(timeout=60)
            subscribers.join(10)
            floor_during = floor_results.get(timeout=60)
            floor.join(10)
            steps = client.get(f"/trials/{trial_id}").json()["steps"]
    finally:
        server.stop()
        stop_firmwares(firmwares)
    summary = trial["summary"] or {}
    expected = list(range(steps))
    return {
        "rig": rig,
        "duration_s": duration,
        "poll_interval_s": interval,
        "polls": len(latencies),
        "poll_p50_ms": 1000 * statistics.median(latencies),
        "poll_p99_ms": 1000 * _percentile(latencies, 0.99),
        "steps_logged": steps,
        "subscribers_with_every_step": sum(r == expected for r in received),
        "subscribers": SUBSCRIBERS,
        "loop_p50_period_error_ms": summary.get("p50_period_error_ms"),
        "loop_p99_period_error_ms": summary.get("p99_period_error_ms"),
        "loop_max_period_error_ms": summary.get("max_period_error_ms"),
        "loop_overruns": summary.get("overruns"),
        "trial_status": trial["status"],
        "floor_during_load": floor_during,
    }


def _paced_trial(server: ServerProcess, rig: str, duration: float, hostile: int) -> dict[str, Any]:
    """One paced trial for ``duration`` s, beside ``hostile`` hostile clients if any."""
    with server.client() as client:
        body = {"rig": rig, "realtime": True, "options": {"max_duration_s": duration + 60}}
        trial_id = client.post("/trials", json=body).raise_for_status().json()["id"]
        answers: dict[str, int] = {}
        floor_results: multiprocessing.Queue[dict[str, Any]] = multiprocessing.Queue()
        floor = multiprocessing.Process(target=_floor_process, args=(duration, floor_results))
        floor.start()
        if hostile:
            results: multiprocessing.Queue[dict[str, int]] = multiprocessing.Queue()
            clients = multiprocessing.Process(
                target=hostile_clients.run, args=(server.port, hostile, duration, results)
            )
            clients.start()
            answers = results.get(timeout=duration + 120)
            clients.join(10)
        else:
            time.sleep(duration)
        trial = client.post(f"/trials/{trial_id}/abort").json()
        steps = client.get(f"/trials/{trial_id}").json()["steps"]
        beside = floor_results.get(timeout=60)
        floor.join(10)
    summary = trial["summary"] or {}
    return {
        "floor": beside,
        "steps": steps,
        "overruns": summary.get("overruns"),
        "p99_period_error_ms": summary.get("p99_period_error_ms"),
        "max_period_error_ms": summary.get("max_period_error_ms"),
        "answers": answers,
    }


def bench_hostile(rig: str, duration: float, clients: int = 4) -> dict[str, Any]:
    server, firmwares = start_server(rig)
    try:
        quiet = _paced_trial(server, rig, duration, 0)
        hostile = _paced_trial(server, rig, duration, clients)
        with server.client() as client:
            ok = client.get("/health").json()["status"]
    finally:
        server.stop()
        stop_firmwares(firmwares)
    return {
        "rig": rig,
        "duration_s": duration,
        "quiet": quiet,
        "hostile": hostile,
        "health": ok,
    }


def _print_hostile(result: dict[str, Any]) -> None:
    for label in ("quiet", "hostile"):
        r = result[label]
        print(
            f"{label:>7}: {r['overruns']} of {r['steps']} steps > 5 ms late, period error p99"
            f" {r['p99_period_error_ms']:.1f} / max {r['max_period_error_ms']:.1f} ms"
        )
        _print_floor("   floor beside it (pacer alone, own process)", r["floor"])
    for answer, count in sorted(result["hostile"]["answers"].items()):
        print(f"  {answer}: {count}")
    print(f"health after: {result['health']}")


def _print_floor(label: str, floor: dict[str, Any]) -> None:
    print(
        f"{label}: period error p50 {floor['p50_period_error_ms']:.2f} / p99"
        f" {floor['p99_period_error_ms']:.2f} / max {floor['max_period_error_ms']:.1f} ms,"
        f" {floor['overruns']} of {floor['steps']} steps > 5 ms late"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rig", choices=("virtual", "hardware", "sim"), default="virtual")
    parser.add_argument("--duration", type=float, default=30.0)
    parser.add_argument("--poll-interval", type=float, default=0.1)
    parser.add_argument("--rows", type=int, default=100_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path)
    parser.add_argument("--hostile", action="store_true", help="overruns under hostile uploads")
    args = parser.parse_args()
    if args.hostile:
        hostile = bench_hostile(args.rig, args.duration)
        _print_hostile(hostile)
        if args.json:
            args.json.write_text(json.dumps(hostile, indent=2))
        return
    logging_result = bench_logging(args.rows, args.repeats)
    print(
        f"step logging: {logging_result['median_steps_per_s']:.0f} steps/s sustained"
        f" (median of {args.repeats}, {args.rows} rows of {NEURONS} activities)"
    )
    floor = bench_floor(args.duration)
    _print_floor(f"floor (pacer alone, no load, {args.duration:.0f} s)", floor)
    load = bench_under_load(args.rig, args.duration, args.poll_interval)
    print(
        f"{CLIENTS} clients polling GET /trials every {args.poll_interval * 1000:.0f} ms during"
        f" a {args.rig} trial: p50 {load['poll_p50_ms']:.1f} ms, p99 {load['poll_p99_ms']:.1f}"
        f" ms ({load['polls']} polls)"
    )
    print(
        f"{load['subscribers_with_every_step']}/{SUBSCRIBERS} WebSocket subscribers received"
        f" every one of {load['steps_logged']} steps"
    )
    print(
        f"control loop: period error p50 {load['loop_p50_period_error_ms']:.2f} / p99"
        f" {load['loop_p99_period_error_ms']:.2f} / max {load['loop_max_period_error_ms']:.1f}"
        f" ms, {load['loop_overruns']} of {load['steps_logged']} steps > 5 ms late"
    )
    _print_floor(
        "floor (pacer alone in a process of its own, during the load)", load["floor_during_load"]
    )
    if args.json:
        result = {"logging": logging_result, "floor": floor, "load": load}
        args.json.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
