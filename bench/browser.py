"""Benchmark: the dashboard in headless Chromium (Debian's, through Playwright).

1. Render: a stored 60 s trial (600 steps, every neuron's activity logged) opened from the
   trials list, from the click to the frame in which every visible plot shows all 600
   steps and the network diagram is coloured; once with the default panels and once with
   every neuron ticked in the explorer. Medians over alternating opens of two such trials.
2. Live: a real-time sim trial at 10 Hz followed from the page. Every ``step`` message's
   arrival is time-stamped (a wrapped WebSocket) and every animation frame records how
   many steps the plots show; a step is dropped if it is not drawn within two frames of
   its arrival. Also the frame-time percentiles during the trial.

    .venv/bin/python -m bench.browser [--opens 7] [--live-s 20]
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import tempfile
from pathlib import Path
from typing import Any

from controllers import GrasperController
from harness.server_process import ServerProcess
from server.step_writer import StepWriter
from server.steps import STEP_COLUMNS
from server.trial_store import TrialStore

CHROMIUM = "/usr/bin/chromium"
STEPS = 600
NEURONS = list(GrasperController.load().activities)

RENDERED = """async ([id, all, steps]) => {
  const visible = () => [...document.querySelectorAll('figure.panel')].filter((p) => !p.hidden);
  const row = document.querySelector(`#trial-rows tr[data-id='${id}'] td`);
  const t0 = performance.now();
  row.click();
  return await new Promise((resolve) => {
    const check = () => {
      const panels = visible();
      const done = panels.length >= (all ? 6 : 5)
        && panels.every((p) => Number(p.dataset.points) === steps)
        && document.querySelector('#network-time').textContent.includes(`trial ${id}`);
      if (done) resolve(performance.now() - t0); else requestAnimationFrame(check);
    };
    requestAnimationFrame(check);
  });
}"""

WRAP_SOCKET = """(() => {
  window.__arrivals = [];
  const Native = window.WebSocket;
  window.WebSocket = class extends Native {
    constructor(...args) {
      super(...args);
      this.addEventListener('message', (e) => {
        if (e.data.startsWith('{"type": "step"')) window.__arrivals.push(performance.now());
      });
    }
  };
  window.__frames = [];
  const tick = (ts) => {
    const el = document.querySelector('#plot-forces');
    window.__frames.push([ts, el ? Number(el.dataset.points || 0) : 0]);
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
})();"""


def _synthetic_trial(store: TrialStore, writer: StepWriter) -> int:
    """A finished 60 s trial with every neuron's activity: the size of a long real one."""
    trial = store.create("sim", {"request": {"object": "cube", "seed": 0}})
    store.record_run(trial.id, NEURONS, {"request": {"object": "cube", "seed": 0}})
    per_phase = STEPS // 9
    for seq in range(STEPS):
        values: dict[str, Any] = {c: 0.0 for c in STEP_COLUMNS}
        values.update(
            seq=seq,
            t=0.1 * seq,
            phase=min(1 + seq // per_phase, 9),
            f1=20 * math.sin(seq / 60) ** 2,
            f2=22 * math.sin(seq / 55) ** 2,
            f3=18 * math.sin(seq / 50) ** 2,
            x_g=0.1 * math.sin(seq / 90),
            z_g=-0.3 - 0.02 * math.cos(seq / 40),
            p_muscle=9 * math.sin(seq / 120) ** 2,
            contraction_mm=14 * math.sin(seq / 120) ** 2,
            activities=[(math.sin(seq / 30 + k) + 1) / 2 for k in range(len(NEURONS))],
            overrun=0,
        )
        writer.submit(trial.id, tuple(values[c] for c in STEP_COLUMNS))
    writer.sync(60)
    phases = [
        {"phase": k, "name": f"phase {k}", "start_t": (k - 1) * per_phase * 0.1,
         "end_t": min(k * per_phase, STEPS - 1) * 0.1,
         "duration_s": (min(k * per_phase, STEPS - 1) - (k - 1) * per_phase) * 0.1}
        for k in range(1, 10)
    ]  # fmt: skip
    summary = {
        "success": True, "steps": STEPS, "duration_s": 59.9, "final_phase": 9, "phases": phases,
        "max_forces_n": [20, 22, 18], "max_total_force_n": 60, "max_muscle_pressure_psig": 9,
        "overruns": 0, "final_object_position": None, "wall_time_s": 60.0,
    }  # fmt: skip
    store.finish(trial.id, "succeeded", None, summary)
    return trial.id


def bench_render(page: Any, url: str, ids: list[int], opens: int) -> dict[str, list[float]]:
    page.goto(url)
    page.wait_for_selector(f"#trial-rows tr[data-id='{ids[-1]}']")
    out: dict[str, list[float]] = {"default panels": [], "every neuron plotted": []}
    for label, every in (("default panels", False), ("every neuron plotted", True)):
        if every:
            page.click("#explorer-box summary")
            page.evaluate(
                "() => { for (const b of document.querySelectorAll('#explorer input'))"
                " b.checked = true; document.querySelector('#explorer input')"
                ".dispatchEvent(new Event('change')); }"
            )
        for k in range(opens + 1):
            ms = float(page.evaluate(RENDERED, [ids[k % 2], every, STEPS]))
            if k:  # the first open also compiles the code paths: left out
                out[label].append(ms)
    return out


def bench_live(browser: Any, url: str, live_s: float) -> dict[str, Any]:
    page = browser.new_page(viewport={"width": 1920, "height": 1080})
    page.add_init_script(WRAP_SOCKET)
    page.goto(url)
    page.wait_for_selector("select[name=rig] option", state="attached")
    page.click("#start")
    page.wait_for_timeout(live_s * 1000)
    arrivals: list[float] = page.evaluate("window.__arrivals")
    frames: list[list[float]] = page.evaluate("window.__frames")
    page.click("#abort")
    page.close()
    # the plots also show the steps replayed before the stream went live: those come first
    first_live = frames[-1][1] - len(arrivals)
    dropped, latencies = 0, []
    for k, arrived in enumerate(arrivals):
        need = first_live + k + 1
        drawn = next((ts for ts, points in frames if ts >= arrived and points >= need), None)
        if drawn is None or sum(1 for ts, _ in frames if arrived <= ts <= drawn) > 2:
            dropped += 1
        if drawn is not None:
            latencies.append(drawn - arrived)
    deltas = [b[0] - a[0] for a, b in itertools.pairwise(frames)]
    deltas.sort()
    return {
        "live steps": len(arrivals),
        "dropped": dropped,
        "median latency ms": statistics.median(latencies) if latencies else None,
        "max latency ms": max(latencies) if latencies else None,
        "frame p50 ms": deltas[len(deltas) // 2],
        "frame p99 ms": deltas[int(0.99 * (len(deltas) - 1))],
        "frames over 50 ms": sum(1 for d in deltas if d > 50),
        "frames": len(deltas),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--opens", type=int, default=7)
    parser.add_argument("--live-s", type=float, default=20.0)
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "bench.sqlite"
        store, writer = TrialStore(db), StepWriter(db)
        ids = [_synthetic_trial(store, writer) for _ in range(2)]
        writer.close()
        store.close()
        server = ServerProcess(db).start()
        try:
            with sync_playwright() as pw:
                browser = pw.chromium.launch(
                    executable_path=CHROMIUM, args=["--headless", "--no-sandbox", "--disable-gpu"]
                )
                page = browser.new_page(viewport={"width": 1920, "height": 1080})
                render = bench_render(page, server.url, ids, args.opens)
                page.close()
                live = bench_live(browser, server.url, args.live_s)
                browser.close()
        finally:
            server.stop()
    for label, times in render.items():
        print(
            f"render 600-step trial view, {label}: median {statistics.median(times):.0f} ms"
            f" (min {min(times):.0f}, max {max(times):.0f}, n = {len(times)})"
        )
    print("live 10 Hz trial:", ", ".join(f"{k} {v:.1f}" if isinstance(v, float) else f"{k} {v}"
                                         for k, v in live.items()))  # fmt: skip


if __name__ == "__main__":
    main()
