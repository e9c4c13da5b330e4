"""The rig panel's bring-up controls in a real browser on a server with the virtual rig."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest

pytestmark = pytest.mark.slow
POSITION = re.compile(r"position ([\d.]+), ([\d.]+), ([\d.]+) mm")


def position(text: str) -> tuple[float, float, float]:
    found = POSITION.search(text)
    assert found, f"no position in {text!r}"
    x, y, z = (float(v) for v in found.groups())
    return x, y, z


def test_jog_from_the_rig_panel_reads_the_new_position_and_a_refusal_names_the_limit(
    virtual_rig_panel: tuple[Any, Any], tmp_path: Path
) -> None:
    from playwright.sync_api import expect

    page, virtual = virtual_rig_panel
    expect(page.locator("#rig-panel .rig[data-rig=sim] .bringup")).to_have_count(0)
    out = virtual.locator(".bringup-out")

    virtual.get_by_role("button", name="Home").click()
    expect(out).to_contain_text("sent: G28", timeout=60_000)
    x0, y0, z0 = position(out.inner_text())

    virtual.locator("select[name=step]").select_option("1")
    virtual.get_by_role("button", name="jog y +").click()
    expect(out).to_contain_text("sent: G1 X", timeout=60_000)
    assert position(out.inner_text()) == pytest.approx((x0, y0 + 1.0, z0), abs=0.01)
    page.wait_for_timeout(2500)  # a header refresh keeps the controls and their answer
    expect(out).to_contain_text("sent: G1 X")
    virtual.screenshot(path=str(tmp_path / "rig-panel-bringup.png"))

    virtual.locator("select[name=port]").select_option("muscle")
    virtual.locator("input[name=psig]").fill("20")
    virtual.get_by_role("button", name="Set").click()
    expect(out).to_have_class(re.compile("error"), timeout=60_000)
    expect(out).to_contain_text("422")
    expect(out).to_contain_text("outside 0..12.0 psig; nothing was sent")
