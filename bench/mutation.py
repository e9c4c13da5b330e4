"""Mutation scores of the modules that hold the maths and the safety limits (mutmut 3).

    make mutation                                  # every target
    .venv/bin/python -m bench.mutation calibration encoding   # some targets
    .venv/bin/python -m bench.mutation --list

Each target mutates one module (or one class of it) and runs only its own fast tests:
mutmut first records which tests reach which function, then runs, per mutant, the tests
that reach it. Every target works in a copy of the project under ``--workdir`` (default
``/tmp/sns-mutation``), so the work tree stays untouched. A mutant is killed when a test
fails or times out; the score is killed / (killed + survived + no tests). Survivors are
printed as diffs (``mutmut show``) so that each can be killed by a test or explained.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import os
import shutil
import subprocess
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
COPIED = ("controllers", "devices", "sim", "tests", "harness", "pyproject.toml")
KILLED = ("killed", "timeout", "caught by type check", "segfault")


@dataclass(frozen=True, slots=True)
class Target:
    module: str
    tests: tuple[str, ...]
    only: tuple[str, ...] = ("*",)
    """Globs over mutant names, to score some methods of a larger module (``_method_glob``)."""


def _method_glob(module: str, cls: str, *methods: str) -> tuple[str, ...]:
    """mutmut names a method's mutants ``<module>.x\u01c1<Class>\u01c1<method>__mutmut_<n>``."""
    return tuple(f"{module}.x\u01c1{cls}\u01c1{m}__mutmut_*" for m in methods or ("*",))


TARGETS = {
    "calibration": Target("devices/calibration.py", ("tests/reference/test_calibration.py",)),
    "encoding": Target("controllers/encoding.py", ("tests/reference/test_encoding.py",)),
    "jaw_model": Target("sim/jaw_model.py", ("tests/sim/test_jaw_model.py",)),
    "cavity": Target(
        "sim/geometry.py",
        ("tests/sim/test_jaw_model.py",),
        _method_glob("sim.geometry", "JawPressureModel"),
    ),
    "pneumatics": Target("sim/pneumatics.py", ("tests/sim/test_pneumatics.py",)),
    "sns": Target(
        "controllers/sns.py",
        ("tests/controllers/test_sns.py", "tests/reference/test_sns_toolbox.py"),
    ),
    "runtime": Target(
        "controllers/runtime.py",
        (
            "tests/controllers/test_grasper.py::test_compiled_step_matches_layer_by_layer_reference",
            "tests/controllers/test_grasper.py::test_batched_controllers_match_single",
            "tests/reference/test_phase_table.py::test_the_shipped_network_follows_the_phase_table",
            "tests/reference/test_compiled_network.py",
        ),
    ),
    "gantry_limits": Target(
        "devices/marlin/settings.py",
        ("tests/reference/test_limits.py",),
        _method_glob("devices.marlin.settings", "GantryLimits"),
    ),
    "pressure_limits": Target(
        "devices/regulator/driver.py",
        ("tests/reference/test_limits.py",),
        _method_glob("devices.regulator.driver", "PressureLimits"),
    ),
    "gantry_checks": Target(
        "devices/marlin/driver.py",
        ("tests/devices/test_limit_checks.py",),
        _method_glob("devices.marlin.driver", "MarlinGantry", "move", "feed_limit"),
    ),
    "regulator_checks": Target(
        "devices/regulator/driver.py",
        ("tests/devices/test_regulator.py", "tests/devices/test_limit_checks.py"),
        _method_glob(
            "devices.regulator.driver", "PneumaticRegulator", "send", "set_muscle_contraction"
        ),
    ),
}


def _prepare(name: str, target: Target, workdir: Path) -> Path:
    here = workdir / name
    shutil.rmtree(here, ignore_errors=True)
    here.mkdir(parents=True)
    for item in COPIED:
        src = ROOT / item
        if src.is_dir():
            shutil.copytree(src, here / item, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, here / item)
    config = {
        "source_paths": ["controllers", "devices", "sim"],
        "only_mutate": [target.module],
        "pytest_add_cli_args": ["-p", "no:cacheprovider", "-q"],
        "pytest_add_cli_args_test_selection": list(target.tests),
        "use_git_change_detection": False,
    }
    with open(here / "pyproject.toml", "a") as fh:
        fh.write("\n[tool.mutmut]\n")
        for key, value in config.items():
            fh.write(f"{key} = {json.dumps(value)}\n")
    return here


def _mutmut(here: Path, *args: str) -> str:
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    done = subprocess.run(
        [str(BIN / "mutmut"), *args], cwd=here, env=env, capture_output=True, text=True
    )
    if done.returncode != 0:
        raise RuntimeError(f"mutmut {' '.join(args)} failed:\n{done.stdout}\n{done.stderr}")
    return done.stdout


def run_target(name: str, target: Target, workdir: Path) -> dict[str, object]:
    here = _prepare(name, target, workdir)
    _mutmut(here, "run", *target.only)
    statuses: dict[str, str] = {}
    for line in _mutmut(here, "results", "--all", "true").splitlines():
        key, _, status = line.strip().rpartition(": ")
        if key and any(fnmatch.fnmatch(key, glob) for glob in target.only):
            statuses[key] = status
    counts = Counter(statuses.values())
    killed = sum(counts[s] for s in KILLED)
    scored = killed + counts["survived"] + counts["no tests"]
    survivors = sorted(k for k, s in statuses.items() if s not in KILLED and s != "skipped")
    return {
        "target": name,
        "module": target.module,
        "only": target.only,
        "mutants": len(statuses),
        "counts": dict(counts),
        "score": killed / scored if scored else 1.0,
        "survivors": {k: _mutmut(here, "show", k) for k in survivors},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("targets", nargs="*", help=f"any of {', '.join(TARGETS)} (default all)")
    parser.add_argument("--workdir", type=Path, default=Path("/tmp/sns-mutation"))
    parser.add_argument("--json", type=Path, help="also write the results here")
    parser.add_argument("--list", action="store_true", help="list the targets and exit")
    args = parser.parse_args()
    if args.list:
        for name, t in TARGETS.items():
            print(f"{name:16} {t.module} {list(t.only)} <- {' '.join(t.tests)}")
        return
    unknown = [t for t in args.targets if t not in TARGETS]
    if unknown:
        parser.error(f"unknown targets {unknown}; choose from {list(TARGETS)}")
    results = [run_target(n, TARGETS[n], args.workdir) for n in args.targets or TARGETS]
    print("| target | module | mutants | killed | survived | no tests | score |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for r in results:
        c: dict[str, int] = r["counts"]  # type: ignore[assignment]
        print(f"| {r['target']} | {r['module']} | {r['mutants']} |"
              f" {sum(c.get(s, 0) for s in KILLED)} | {c.get('survived', 0)} |"
              f" {c.get('no tests', 0)} | {100 * float(r['score']):.1f} % |")  # type: ignore[arg-type]  # fmt: skip
    for r in results:
        for key, diff in r["survivors"].items():  # type: ignore[attr-defined]
            print(f"\n--- survivor {key}\n{diff}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
