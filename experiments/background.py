"""Experiments a long-lived process (the server) runs in the background, one at a time.

Each run is a child process (``experiments.run_process``) that writes its episodes to the
database itself; this object only launches, reaps and asks to abort. A run that dies
before it could record anything is marked ``failed`` with the tail of its output. The
local engine's workers are capped at this machine's CPU count, so that a request cannot
oversubscribe the host that also runs the rigs.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import threading
from pathlib import Path
from typing import IO

from experiments.config import ExperimentConfig
from experiments.errors import ExperimentConflict, InvalidExperiment
from experiments.runner import Engine, create_experiment, make_engine, reopen_experiment
from experiments.store import ExperimentStore

LOG_TAIL = 2000


class BackgroundRuns:
    def __init__(self, db: Path | str, max_workers: int | None = None) -> None:
        self.db = Path(db)
        self.store = ExperimentStore(self.db)
        self.max_workers = max_workers or os.cpu_count() or 1
        self._runs: list[tuple[int, subprocess.Popen[bytes], IO[bytes]]] = []
        self._lock = threading.Lock()

    def engine(self, name: str, workers: int, address: str | None) -> Engine:
        """The engine of a request; a run on this machine gets at most its CPU count."""
        engine = make_engine(name, workers, address)
        if engine.address is None and workers > self.max_workers:
            raise InvalidExperiment(
                "workers", f"this server has {self.max_workers} CPUs: at most {self.max_workers}"
            )
        return engine

    def _admit(self) -> None:
        running = next(iter(self.running()), None)
        if running is not None:
            raise ExperimentConflict(
                f"experiment {running} is running on this server (one at a time): abort it or"
                " wait for it to finish"
            )

    def start(self, config: ExperimentConfig, engine: Engine) -> int:
        """Record and launch an experiment (``engine.preflight()`` is the caller's, as it
        may wait for a network)."""
        with self._lock:
            self._admit()
            experiment_id = create_experiment(self.store, config, engine)
            self._launch(experiment_id, engine)
        return experiment_id

    def resume(self, experiment_id: int) -> int:
        row = self.store.get(experiment_id)
        chosen = self.engine(row.engine, min(row.workers, self.max_workers), row.address)
        with self._lock:
            self._admit()
            reopen_experiment(self.store, experiment_id)
            self._launch(experiment_id, chosen)
        return experiment_id

    def _launch(self, experiment_id: int, engine: Engine) -> None:
        log = tempfile.TemporaryFile()  # noqa: SIM115  (closed by reap)
        address = ["--address", engine.address] if engine.address else []
        command = [
            sys.executable, "-m", "experiments.run_process", "--db", str(self.db),
            "--id", str(experiment_id), "--engine", engine.name,
            "--workers", str(engine.workers), *address, "--parent", str(os.getpid()),
        ]  # fmt: skip
        proc = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=log, stderr=log)
        self._runs.append((experiment_id, proc, log))

    def reap(self) -> None:
        """Forget finished runs; mark one that died without ending its experiment failed
        (unless a newer run of the same experiment, a resume, owns it now)."""
        for run in list(self._runs):
            experiment_id, proc, log = run
            code = proc.poll()
            if code is None:
                continue
            self._runs.remove(run)
            log.seek(0)
            tail = log.read().decode(errors="replace")[-LOG_TAIL:].strip()
            log.close()
            row = self.store.get(experiment_id)
            newer = any(i == experiment_id for i, _, _ in self._runs)
            owner = row.runner_pid == proc.pid or (row.runner_pid == os.getpid() and not newer)
            if row.status == "running" and owner:
                self.store.finish(
                    experiment_id, "failed", f"its runner exited with status {code}: {tail}"
                )

    def running(self) -> list[int]:
        """Experiments of this server still running (a runner may outlive its last write)."""
        self.reap()
        return [i for i, _, _ in self._runs if self.store.get(i).status == "running"]

    def abort(self, experiment_id: int) -> None:
        """Ask the experiment's runner, in whichever process, to stop after this step."""
        if self.store.get(experiment_id).status == "running":
            self.store.request_abort(experiment_id)
