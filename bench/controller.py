"""Benchmarks of the SNS controller: ``.venv/bin/python -m bench.controller``.

1. One grasper control step, batch 1, numpy path (``GrasperController.step``).
2. Batched controller steps per second at batch 4096 (``BatchedGrasperController``).
3. Side by side against SNS-Toolbox 1.5.2 (numpy and torch backends): one step of the same
   random dense non-spiking network (one population, dense self-connection) at n = 50 and
   n = 1000; rounds are interleaved so that load from other processes hits all alike.
4. Wall time of the full Table 1 training of all layers from random conductances, with
   the end-to-end figures of the result (``--skip-training`` to omit, ``--training-only``
   for this one alone, ``--seed``).

Everything runs on one thread (OpenBLAS and torch) so figures compare like with like.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np


def _per_call(fn: Callable[[], object], calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls


def recorded_observations() -> list[list[float]]:
    """Observations of a scripted pick-and-place, so the timed steps cross every phase."""
    from controllers import GrasperController
    from controllers.scripted import run_pick_and_place

    ctl = GrasperController.load()
    start, obj, target = (0.1, -0.2, -0.05), (0.0, 0.0, -0.315), (0.15, 0.15, -0.335)
    trace = run_pick_and_place(ctl, start, obj, target)
    return [r.tolist() for r in trace.readings]


def bench_single(rounds: int) -> dict[str, float]:
    from controllers import GrasperController

    ctl = GrasperController.load()
    observations = recorded_observations()
    arrays = [np.array(o) for o in observations]
    samples = []
    for _ in range(rounds):
        ctl.reset()
        start = time.perf_counter()
        for obs in arrays:
            ctl.step(obs)
        samples.append((time.perf_counter() - start) / len(arrays))
    return {
        "steps_per_round": float(len(arrays)),
        "median_us": statistics.median(samples) * 1e6,
        "best_us": min(samples) * 1e6,
    }


def bench_batched(batch: int, rounds: int) -> dict[str, float]:
    from controllers.batched import BatchedGrasperController

    rng = np.random.default_rng(0)
    ctl = BatchedGrasperController.load(batch)
    obs = np.concatenate(
        [
            rng.uniform([-0.25, -0.25, -0.5] * 3, [0.25, 0.25, 0.0] * 3, (batch, 9)),
            rng.uniform(0.0, 30.0, (batch, 3)),
        ],
        axis=1,
    )
    samples = [_per_call(lambda: ctl.step(obs), 20) for _ in range(rounds)]
    med = statistics.median(samples)
    return {"batch": float(batch), "median_ms": med * 1e3, "steps_per_s": batch / med}


def _toolbox_network(g: np.ndarray, e: np.ndarray, n: int) -> object:
    from sns_toolbox.connections import NonSpikingMatrixConnection
    from sns_toolbox.networks import Network
    from sns_toolbox.neurons import NonSpikingNeuron

    net = Network()
    neuron = NonSpikingNeuron(
        membrane_capacitance=5.0, membrane_conductance=1.0, resting_potential=0.0
    )
    net.add_population(neuron, [n], name="pop")
    net.add_connection(
        NonSpikingMatrixConnection(g, e, np.zeros((n, n)), np.full((n, n), 20.0)), "pop", "pop"
    )
    net.add_input("pop", size=n)
    net.add_output("pop")
    return net


def bench_toolbox(n: int, rounds: int) -> dict[str, float]:
    import torch

    from controllers.sns import SNSNetwork

    torch.set_num_threads(1)
    rng = np.random.default_rng(n)
    g = rng.uniform(0.0, 2.0 / n, (n, n))
    e = rng.uniform(-40.0, 100.0, (n, n))
    dt = 0.1
    ours = SNSNetwork.from_conductances(
        np.full(n, 5.0), np.ones(n), np.zeros(n), np.zeros(n), np.full(n, 20.0), g, e, dt
    )
    net = _toolbox_network(g, e, n)
    tb_np = net.compile(dt=dt, backend="numpy")  # type: ignore[attr-defined]
    tb_torch = net.compile(dt=dt, backend="torch")  # type: ignore[attr-defined]
    x = rng.uniform(0.0, 20.0, n)
    x_t = torch.as_tensor(x, dtype=torch.float32)
    st64, st32 = ours.stepper(np.float64), ours.stepper(np.float32)
    # Same model: after 300 steps both sit near the same steady state of Eq. 1.
    for _ in range(300):
        u_ours, u_tb = st64.step(x), tb_np(x)
    agreement = float(np.abs(u_ours - np.asarray(u_tb)).max() / 20.0)
    calls = 400 if n <= 100 else 10
    runs: dict[str, list[float]] = {"ours_f64": [], "ours_f32": [], "tb_numpy": [], "tb_torch": []}
    with torch.no_grad():
        for _ in range(rounds):
            runs["ours_f64"].append(_per_call(lambda: st64.step(x), calls))
            runs["ours_f32"].append(_per_call(lambda: st32.step(x), calls))
            runs["tb_numpy"].append(_per_call(lambda: tb_np(x), calls))
            runs["tb_torch"].append(_per_call(lambda: tb_torch(x_t), calls))
    med = {k: statistics.median(v) * 1e6 for k, v in runs.items()}
    return {
        "n": float(n),
        **{f"{k}_us": v for k, v in med.items()},
        "speedup_f64_vs_tb_numpy": med["tb_numpy"] / med["ours_f64"],
        "speedup_f64_vs_tb_torch": med["tb_torch"] / med["ours_f64"],
        "speedup_f32_vs_tb_torch": med["tb_torch"] / med["ours_f32"],
        "steady_state_agreement": agreement,
    }


def bench_training(seed: int) -> dict[str, float]:
    """The whole network from random conductances at Table 1 settings, and its figures."""
    from controllers.evaluation import evaluate
    from controllers.training import TrainingConfig, train_all

    cfg = TrainingConfig(seed=seed)
    start = time.perf_counter()
    layers, reports = train_all(cfg)
    wall = time.perf_counter() - start
    figures = evaluate(layers, cfg.thresholds, seed=seed + 1)
    return {"wall_s": wall, **{f"{r.name}_s": r.seconds for r in reports}, **figures}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=31, help="timed rounds per figure")
    parser.add_argument("--skip-training", action="store_true")
    parser.add_argument("--training-only", action="store_true")
    parser.add_argument("--seed", type=int, default=0, help="training seed")
    args = parser.parse_args()
    print(f"# controller benchmarks, {time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}")
    print(f"load average at start: {os.getloadavg()}")
    results = {}
    if not args.training_only:
        results["single_step"] = bench_single(args.rounds)
        results["batched_4096"] = bench_batched(4096, args.rounds)
        results["toolbox_n50"] = bench_toolbox(50, args.rounds)
        results["toolbox_n1000"] = bench_toolbox(1000, max(5, args.rounds // 3))
    if not args.skip_training:
        results["training_table1"] = bench_training(args.seed)
    for name, figures in results.items():
        print(f"\n## {name}")
        for key, value in figures.items():
            print(f"{key:>28}: {value:.4g}")
    print(f"\nload average at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
