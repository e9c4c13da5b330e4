"""The rigs the contract suite runs against.

Every entry of ``RIG_CASES`` is one rig implementation. ``open`` is an async context
manager factory that yields a fresh, NOT yet connected rig and cleans up whatever the rig
needs around it (e.g. virtual firmwares on pseudo-terminals) when the block exits. To add
a rig, append one entry::

    @asynccontextmanager
    async def _my_rig() -> AsyncIterator[Rig]:
        ...set up (ports, processes)...
        rig = MyRig(...)
        try:
            yield rig
        finally:
            await rig.close()
            ...tear down...

    RIG_CASES.append(RigCase("my-rig", _my_rig, deterministic=False))

``deterministic`` enables the check that two fresh rigs fed the same commands read the
same observations (simulations only).
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from contextlib import AbstractAsyncContextManager, asynccontextmanager
from dataclasses import dataclass

import pytest

from devices.rig import Rig


@dataclass(frozen=True)
class RigCase:
    name: str
    open: Callable[[], AbstractAsyncContextManager[Rig]]
    deterministic: bool = False


@asynccontextmanager
async def _sim_rig() -> AsyncIterator[Rig]:
    from sim.rig import SimRig
    from sim.task import TaskSpec

    rig = SimRig(TaskSpec())
    try:
        yield rig
    finally:
        await rig.close()


@asynccontextmanager
async def _virtual_hardware_rig() -> AsyncIterator[Rig]:
    from devices.hardware_rig import HardwareRig
    from devices.virtual_hardware import VirtualHardware

    with VirtualHardware() as hw:
        rig = HardwareRig.from_ports(hw.ports.gantry, hw.ports.regulator, kind="virtual")
        try:
            yield rig
        finally:
            await rig.close()


RIG_CASES: list[RigCase] = [
    RigCase("sim", _sim_rig, deterministic=True),
    RigCase("virtual-hardware", _virtual_hardware_rig),
]


@pytest.fixture(params=RIG_CASES, ids=[case.name for case in RIG_CASES])
def rig_case(request: pytest.FixtureRequest) -> RigCase:
    case: RigCase = request.param
    return case
