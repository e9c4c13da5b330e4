"""The virtual Marlin's settings and the fixed texts it prints (boot banner, M115).

Defaults are a CR-10 S5 as SPEC section 5 describes it; ``latency_s`` makes an M400 + M114
round trip take about 25 ms, as on the authors' rig.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from devices.marlin.planner import Kinematics

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Dialect:
    """How a Marlin-compatible firmware words its replies (Marlin 1.x/2.x, emulators)."""

    position_on_ok: bool = False
    """M114's position on the ``ok`` line itself (``ok X:0.00 ... Count: A:0 B:0 C:0``)."""
    count_form: str = "Count X: {x} Y:{y} Z:{z}"
    resend_form: str = "Resend: {n}"
    ok_suffix: str = ""
    """Anything after ``ok`` (e.g. `` T:25.00 /0.00``, temperatures on every ok)."""
    idle_wait_s: float = 0.0
    """``wait`` lines every so often while idle (0: never)."""
    newline: str = "\n"
    steps_form: str = "echo: M92 X{x:.2f} Y{y:.2f} Z{z:.2f} E93.00"
    """The steps-per-mm line of the settings report (M503, and the boot banner)."""


DIALECTS = {
    "marlin2": Dialect(),
    "ok_position": Dialect(
        position_on_ok=True,
        count_form="Count: A:{x} B:{y} C:{z}",
        steps_form="echo:  M92 X{x:.2f} Y{y:.2f} Z{z:.2f} E93.00",  # Marlin 1.x
    ),
    "terse": Dialect(
        resend_form="Resend:{n}",
        ok_suffix=" T:25.00 /0.00",
        newline="\r\n",
        steps_form="echo:M92 X{x:.3f} Y{y:.3f} Z{z:.3f}",
    ),
    "rs": Dialect(
        resend_form="rs N{n}",
        count_form="Count X:{x} Y:{y} Z:{z}",
        idle_wait_s=0.3,
        steps_form="echo:  M92 X{x:g} Y{y:g} Z{z:g} E93",
    ),
}
"""The dialects the virtual Marlin can speak (``VirtualMarlinSettings(dialect=...)``)."""


@dataclass(frozen=True, slots=True)
class VirtualMarlinSettings:
    emergency_parser: bool = True
    advanced_ok: bool = False
    reset_on_open: bool = True
    """True: like a board whose DTR line resets it (banner on open); False: no reset, no banner."""
    boot_s: float = 0.1
    latency_s: float = 0.012
    """Turnaround of each command (M400 + M114 take ~25 ms, as on the authors' rig)."""
    busy_interval_s: float = 2.0
    stall_s: float = 6.0
    """How long the ``busy_stall`` fault holds a command (reporting busy meanwhile)."""
    temperature_report_s: float = 0.0
    """Unsolicited temperature (and ``//action:``) lines every so often; 0 disables them."""
    start_mm: Vec3 = (0.0, 0.0, 0.0)
    home_mm: Vec3 = (0.0, 0.0, 0.0)
    homing_feed_mm_s: Vec3 = (50.0, 50.0, 4.0)
    bed_mm: Vec3 = (510.0, 510.0, 510.0)
    max_feed_mm_s: Vec3 = (300.0, 300.0, 5.0)
    acceleration: bool = False
    """True: trapezoidal ramps as Marlin plans them, with the three limits below. False
    (default): every move at constant speed, so that a control step's move stays within its
    period (with Marlin's ramps a 0.25 mm z step takes 0.10 s; see docs/hardware.md)."""
    max_accel_mm_s2: Vec3 = (3000.0, 3000.0, 100.0)
    travel_accel_mm_s2: float = 3000.0
    junction_deviation_mm: float = 0.013
    """The planner's limits: Marlin 2.x defaults (``devices.marlin.planner.Kinematics``)."""
    steps_per_mm: Vec3 = (80.0, 80.0, 800.0)
    report_settings: bool = True
    """M503 reports the settings (False: a firmware built with DISABLE_M503)."""
    workspace_offset_mm: Vec3 = (0.0, 0.0, 0.0)
    """Logical minus native position (Marlin's M206 home offset or a G92 shift): M114's
    ``X: Y: Z:`` are logical, its stepper counts native, so they disagree by this."""
    planner_blocks: int = 16
    seed: int = 0
    dialect: Dialect = field(default_factory=Dialect)
    firmware_name: str = "Marlin 2.0.9.3 (virtual)"
    """M115's FIRMWARE_NAME; empty: M115 is an unknown command (no capabilities at all)."""

    @property
    def kinematics(self) -> Kinematics:
        marlin = Kinematics(
            self.max_feed_mm_s,
            self.max_accel_mm_s2,
            self.travel_accel_mm_s2,
            self.junction_deviation_mm,
        )
        return marlin if self.acceleration else marlin.without_ramps()


def banner_lines(s: VirtualMarlinSettings) -> list[str]:
    """What a CR-10 S5's Marlin prints when it boots (``start`` first)."""
    return [
        "start",
        "echo:Marlin 2.0.9.3",
        "echo: Last Updated: 2022-02-27 | Author: (sns-grasper, virtual CR-10 S5)",
        "echo: Free Memory: 3122  PlannerBufferBytes: 1232",
        "echo:Hardcoded Default Settings Loaded",
        *settings_lines(s),
    ]


def settings_lines(s: VirtualMarlinSettings) -> list[str]:
    """The settings report (M503; the banner prints it too), steps per mm in the dialect's form."""
    x, y, z = s.steps_per_mm
    return [
        "echo:; Steps per unit:",
        s.dialect.steps_form.format(x=x, y=y, z=z),
        "echo:; Maximum feedrates (units/s):",
        f"echo: M203 X{s.max_feed_mm_s[0]:.2f} Y{s.max_feed_mm_s[1]:.2f} Z{s.max_feed_mm_s[2]:.2f}",
        "echo:; Maximum Acceleration (units/s2):",
        f"echo: M201 X{s.max_accel_mm_s2[0]:.2f} Y{s.max_accel_mm_s2[1]:.2f}"
        f" Z{s.max_accel_mm_s2[2]:.2f}",
        "echo:; Acceleration (units/s2) (T=Travel):",
        f"echo: M204 T{s.travel_accel_mm_s2:.2f}",
        "echo:; Advanced (J=Junction Deviation):",
        f"echo: M205 J{s.junction_deviation_mm:.3f}",
    ]


def capability_lines(s: VirtualMarlinSettings) -> list[str]:
    """The M115 reply: firmware name and ``Cap:`` flags."""
    ep = int(s.emergency_parser)
    return [
        f"FIRMWARE_NAME:{s.firmware_name}"
        " SOURCE_CODE_URL:github.com/MarlinFirmware/Marlin PROTOCOL_VERSION:1.0"
        " MACHINE_TYPE:CR-10 S5 EXTRUDER_COUNT:1",
        "Cap:SERIAL_XON_XOFF:0",
        "Cap:EEPROM:1",
        "Cap:AUTOREPORT_TEMP:1",
        f"Cap:EMERGENCY_PARSER:{ep}",
        "Cap:HOST_ACTION_COMMANDS:1",
    ]
