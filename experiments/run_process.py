"""``python -m experiments.run_process``: one experiment run in a process of its own.

The server launches experiments this way (``experiments.background``), so that their
episodes never share its interpreter with a rig's control loop: the runner lowers its
own priority (its workers inherit it) and stops, keeping what finished, when the process
that launched it is gone or an abort is recorded in the database.
"""

from __future__ import annotations

import argparse
import os
import sys

from experiments.errors import ExperimentError
from experiments.runner import make_engine, run_experiment
from experiments.store import ExperimentStore

NICENESS = 10


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.run_process")
    parser.add_argument("--db", required=True)
    parser.add_argument("--id", type=int, required=True)
    parser.add_argument("--engine", default="local")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--address", default=None)
    parser.add_argument("--parent", type=int, required=True, help="stop when this pid is gone")
    args = parser.parse_args(argv)
    os.nice(NICENESS)
    store = ExperimentStore(args.db)

    def parent_gone() -> str | None:
        return None if os.getppid() == args.parent else "the server that started it stopped"

    try:
        run_experiment(
            store, args.id, make_engine(args.engine, args.workers, args.address),
            should_stop=parent_gone,
        )  # fmt: skip
    except ExperimentError as exc:
        print(f"experiment {args.id}: {exc}", file=sys.stderr)
        return 1
    finally:
        store.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
