"""``grasper calibrate``: fit jaw and muscle measurements, store them as profiles, activate one.

It works on the database of ``grasper serve`` (``--db``, else the server's settings: the
``GRASPER_DB`` variable or ``grasper.toml``, else ``data/grasper.sqlite``); a profile
activated here is what the server's next trial runs with.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

app = typer.Typer(
    help="Fit calibration data (jaw Eq. 7, muscle Eq. 9) and manage calibration profiles.",
    no_args_is_help=True,
)
DataOption = Annotated[
    Path,
    typer.Option(
        "--data", exists=True, dir_okay=False, help="measurements: CSV with a header, or JSON rows"
    ),
]
DbOption = Annotated[
    Path | None, typer.Option(help="SQLite file of `grasper serve` [default: the server's]")
]
JsonOption = Annotated[bool, typer.Option("--json", help="print JSON instead of tables")]


def _fail(message: str) -> typer.Exit:
    typer.secho(f"grasper calibrate: {message}", fg=typer.colors.RED, err=True)
    return typer.Exit(2)


def _store(db: Path | None) -> Any:
    from server.calibration_store import CalibrationStore
    from server.settings import ServerSettings

    path = db if db is not None else ServerSettings().db  # type: ignore[call-arg]
    return CalibrationStore(path, migrate=True)


def _read(path: Path) -> list[dict[str, Any]]:
    from calibration.tables import parse_csv, parse_json_rows

    text = path.read_text(encoding="utf-8-sig")
    if path.suffix.lower() == ".json":
        try:
            return parse_json_rows(json.loads(text))
        except json.JSONDecodeError as exc:
            raise _fail(f"{path}: not JSON ({exc})") from None
    return parse_csv(text)


def _print_fit(report: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    preview = report["preview"]
    console.print(
        f"read {preview['rows']} rows: "
        + ", ".join(
            f"{c['header']} -> {c['quantity']} [{c['canonical_unit']}]" for c in preview["columns"]
        ),
        markup=False,
    )
    table = Table(title=report["form"])
    for col in ("coefficient", "estimate", "SE", "t", "p", "95% CI"):
        table.add_column(col, justify="right")
    for c in report["coefficients"]:
        table.add_row(
            c["name"],
            f"{c['estimate']:.6g}",
            f"{c['std_error']:.3g}",
            f"{c['t']:.3g}",
            f"{c['p_value']:.3g}",
            f"[{c['ci_low']:.5g}, {c['ci_high']:.5g}]",
        )
    console.print(table)
    console.print(
        f"n = {report['n']}, dof = {report['dof']}, RMSE = {report['rmse']:.4g},"
        f" R^2 = {report['r_squared']:.5f}, adjusted R^2 = {report['adj_r_squared']:.5f}"
    )
    if "valid_range_mm" in report:
        lo, hi = report["valid_range_mm"]
        console.print(
            f"valid range {lo:g}..{hi:.2f} mm, {report['top_pressure_psig']:.2f} psig at its top;"
            f" monotone inverse RMSE {report['monotone']['rmse_mm']:.3g} mm"
        )
    for row in report.get("comparison", []):
        if "aic" in row:
            console.print(
                f"  {row['model']:7s} RMSE {row['rmse']:.4g}  adj R^2 {row['adj_r_squared']:.5f}"
                f"  AIC {row['aic']:.1f} (delta {row['delta_aic']:.1f})"
            )
        else:
            console.print(f"  {row['model']:7s} {row['error']}")
    for warning in report["warnings"]:
        console.print(f"[yellow]warning:[/yellow] {warning}")
    if report.get("profile"):
        state = " (active)" if report.get("active") else ""
        console.print(f"stored as profile {report['profile']}{state}")


def _fit(
    kind: str, data: Path, as_json: bool, save: bool, activate: bool, note: str, db: Path | None
) -> None:
    from calibration.errors import CalibrationError
    from calibration.profiles import analyse
    from server.errors import ServerError

    try:
        draft = analyse(kind, _read(data))
        profile: dict[str, Any] | None = None
        if save or activate:
            store = _store(db)
            profile = store.create(draft, note)
            if activate:
                profile = store.activate(profile["id"])
    except CalibrationError as exc:
        raise _fail(f"{data}: {exc.message}") from None
    except ServerError as exc:
        raise _fail(exc.message) from None
    stats = {k: v for k, v in draft["statistics"].items() if k != "plots"}
    report = {
        "kind": kind,
        "profile": profile["id"] if profile else None,
        "active": bool(profile and profile["active"]),
        "fit": draft["fit"],
        **stats,
    }
    if as_json:
        typer.echo(json.dumps(report, indent=2))
    else:
        _print_fit(report)


NoteOption = Annotated[str, typer.Option(help="a note stored with the profile")]
SaveOption = Annotated[bool, typer.Option("--save", help="store the fit as a new profile")]
ActivateOption = Annotated[
    bool, typer.Option("--activate", help="store it and make it the active profile")
]


def _fit_command(kind: str, summary: str) -> None:
    def command(
        data: DataOption,
        as_json: JsonOption = False,
        save: SaveOption = False,
        activate: ActivateOption = False,
        note: NoteOption = "",
        db: DbOption = None,
    ) -> None:
        _fit(kind, data, as_json, save, activate, note, db)

    command.__doc__ = summary
    app.command(kind)(command)


_fit_command(
    "jaw", "Fit Eq. 7 to jaw indentation data (pressure_psig, indentation_mm, force_n[, repeat])."
)
_fit_command(
    "muscle",
    "Fit Eq. 9 to a muscle sweep (pressure_psig, diameter_mm; readings per step averaged).",
)


@app.command("list")
def list_profiles(as_json: JsonOption = False, db: DbOption = None) -> None:
    """The stored profiles; the active one of each kind is marked."""
    profiles = _store(db).list()
    if as_json:
        typer.echo(json.dumps(profiles, indent=2))
        return
    for p in profiles:
        mark = "*" if p["active"] else " "
        rmse = p["summary"].get("rmse")
        fit = f"RMSE {rmse:.4g}" if rmse is not None else "published"
        typer.echo(f"{mark} {p['id']:12s} {p['kind']:6s} {p['created_at']}  {fit}  {p['note']}")


@app.command()
def activate(profile_id: str, db: DbOption = None) -> None:
    """Make a profile the active one of its kind: the server's next trial runs with it."""
    from server.errors import ServerError

    try:
        profile = _store(db).activate(profile_id)
    except ServerError as exc:
        raise _fail(exc.message) from None
    typer.echo(f"{profile['id']} is the active {profile['kind']} profile")


@app.command()
def show(profile_id: str, as_json: JsonOption = False, db: DbOption = None) -> None:
    """One profile: its fit, statistics and data."""
    from server.errors import ServerError

    try:
        profile = _store(db).get(profile_id)
    except ServerError as exc:
        raise _fail(exc.message) from None
    if as_json:
        typer.echo(json.dumps(profile, indent=2))
        return
    stats = profile["statistics"]
    typer.echo(
        f"{profile['id']} ({profile['kind']}, {'active' if profile['active'] else 'inactive'}),"
        f" created {profile['created_at']}: {profile['note']}"
    )
    if "coefficients" in stats:
        _print_fit({**stats, "profile": None})
    else:
        typer.echo(profile["model_form"])
        typer.echo(json.dumps(profile["fit"]["coefficients"]))
