"""``grasper devices list``: the serial ports present and, with ``--probe``, what answers.

Without ``--port`` it lists every port pyserial finds (USB VID:PID, serial number,
description, manufacturer); ``--port SPEC`` (repeatable: a path, a udev symlink or
``serial:<USB serial number>``) lists only those, which is how ports that no USB listing
knows (pseudo-terminals, ser2net URLs) are probed. ``--probe`` opens each port for at most
``--timeout`` seconds, all at once, and sends only questions (``devices.port_probe``).
"""

from __future__ import annotations

import asyncio
import json
import sys
from typing import Annotated, Any

import typer

devices_app = typer.Typer(help="Serial ports: list them and probe what answers on each.")


@devices_app.command("list")
def devices_list(
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    probe: Annotated[
        bool, typer.Option("--probe", help="Ask each port what it is (resets Marlin boards).")
    ] = False,
    port: Annotated[
        list[str] | None,
        typer.Option("--port", help="Only this port (path, symlink, serial:NUMBER); repeatable."),
    ] = None,
    timeout: Annotated[
        float, typer.Option("--timeout", min=0.5, max=30.0, help="Seconds per probe.")
    ] = 4.0,
) -> None:
    """List the serial ports; with --probe, mark those answering like Marlin or the regulator."""
    from devices.errors import NotConnected
    from devices.port_probe import probe_ports
    from devices.serial.ports import PortInfo, list_ports, resolve

    present = list_ports()
    rows: list[dict[str, Any]] = []
    if port:
        for spec in port:
            try:
                device = resolve(spec)
            except ValueError as exc:
                raise typer.BadParameter(str(exc), param_hint="--port") from exc
            except NotConnected as exc:  # no device has that serial number now
                rows.append({**PortInfo(device=spec).as_dict(), "spec": spec, "error": str(exc)})
                continue
            known = next((p for p in present if p.device == device), PortInfo(device=device))
            rows.append({**known.as_dict(), "spec": spec})
    else:
        rows = [p.as_dict() for p in present]
    if probe:
        targets = [r for r in rows if "error" not in r]
        results = asyncio.run(probe_ports([r["device"] for r in targets], timeout_s=timeout))
        for row, result in zip(targets, results, strict=True):
            row["probe"] = result.as_dict()
    if as_json:
        sys.stdout.write(json.dumps({"ports": rows}) + "\n")
    else:
        sys.stdout.write(_table(rows))


def _table(rows: list[dict[str, Any]]) -> str:
    if not rows:
        return "no serial ports found (a pseudo-terminal is listed only with --port PATH)\n"
    header = ["DEVICE", "USB ID", "SERIAL", "DESCRIPTION", "MANUFACTURER"]
    probed = any("probe" in r for r in rows)
    if probed:
        header.append("ANSWERS")
    table = [header]
    for r in rows:
        cells = [r["device"], r["usb_id"], r["serial_number"], r["description"], r["manufacturer"]]
        line = [str(c) if c else "-" for c in cells]
        if probed:
            p = r.get("probe")
            line.append(f"{p['answer']}: {p['detail']}" if p else f"error: {r.get('error')}")
        table.append(line)
    widths = [max(len(row[i]) for row in table) for i in range(len(header))]
    lines = ("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in table)
    return "".join(line.rstrip() + "\n" for line in lines)
