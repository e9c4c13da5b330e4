"""Typed settings of the supervisor: defaults < TOML config file < ``GRASPER_*`` env < CLI.

The config file is ``grasper.toml`` in the working directory, or the file named by
``GRASPER_CONFIG``; its keys are the field names below (``rig = "virtual"``,
``gantry_port = "/dev/ttyUSB0"``, ...). A serial port is a device path (a udev symlink
such as ``/dev/grasper-gantry`` stays valid across replugs), ``serial:<USB serial number>``
(found wherever that device is now, at every open) or a pyserial URL. Settings are
validated as a whole: a host other than loopback without a token, ``rig = "hardware"``
without both serial ports, or a ``serial:`` port without a number, is refused before
anything starts.
"""

from __future__ import annotations

import ipaddress
import os
from pathlib import Path
from typing import Literal

from pydantic import Field, SecretStr, model_validator
from pydantic_settings import (
    BaseSettings,
    PydanticBaseSettingsSource,
    SettingsConfigDict,
    TomlConfigSettingsSource,
)

from devices.serial.ports import SERIAL_PREFIX

RigName = Literal["sim", "virtual", "hardware"]
CONFIG_ENV = "GRASPER_CONFIG"
DEFAULT_CONFIG_FILE = Path("grasper.toml")


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class ServerSettings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="GRASPER_", extra="forbid")

    rig: RigName = Field(
        "sim", description="the rig beside the simulated one: sim, virtual or hardware"
    )
    host: str = Field("127.0.0.1", description="address to bind; non-loopback needs a token")
    port: int = Field(8000, ge=0, le=65535, description="TCP port (0: any free port)")
    db: Path = Field(Path("data/grasper.sqlite"), description="SQLite file of the trial log")
    token: SecretStr | None = Field(None, description="bearer token for mutations and streams")
    gantry_port: str | None = Field(
        None, description="Marlin gantry port: path, serial:<USB serial number> or pyserial URL"
    )
    regulator_port: str | None = Field(
        None, description="regulator port: path, serial:<USB serial number> or pyserial URL"
    )
    flush_interval_s: float = Field(0.25, gt=0, le=1.0, description="step log commit period")
    viewer: bool = Field(True, description="serve the viser 3D view")
    viewer_port: int = Field(8080, ge=0, le=65535, description="first port tried by the 3D view")
    token_file: Path | None = Field(
        None, description="file holding the bearer token (keeps it out of ps and the env)"
    )
    allowed_hosts: list[str] = Field(
        default_factory=list,
        description="extra Host names clients may use (besides loopback and the bound host)",
    )
    max_body_bytes: int = Field(
        64 * 1024, ge=1024, le=16 * 1024 * 1024, description="largest request body accepted"
    )
    body_timeout_s: float = Field(
        10.0, gt=0, le=300, description="a request body must arrive within this time"
    )

    @model_validator(mode="after")
    def _check_consistent(self) -> ServerSettings:
        if self.token_file is not None:
            if self.token is not None:
                raise ValueError("give the token either directly or as --token-file, not both")
            try:
                text = self.token_file.read_text().strip()
            except OSError as exc:
                raise ValueError(f"cannot read the token file {self.token_file}: {exc}") from None
            self.token = SecretStr(text)
        if not is_loopback(self.host) and self.token is None:
            raise ValueError(
                f"refusing to bind {self.host}: serving beyond this machine needs an access"
                " token (--token or GRASPER_TOKEN); bind 127.0.0.1 to serve locally without one"
            )
        if self.token is not None:
            secret = self.token.get_secret_value()
            if secret != secret.strip() or len(secret) < 8 or any(c.isspace() for c in secret):
                raise ValueError(
                    "the access token must be at least 8 characters long, without spaces"
                    " (a header cannot carry leading or trailing whitespace)"
                )
        if self.rig == "hardware" and not (self.gantry_port and self.regulator_port):
            raise ValueError(
                "rig 'hardware' needs both serial ports: --gantry PORT --regulator PORT"
                " (or gantry_port / regulator_port in the config file)"
            )
        for name in ("gantry_port", "regulator_port"):
            spec = getattr(self, name)
            if spec is not None and spec.strip() == SERIAL_PREFIX:
                raise ValueError(
                    f"{name} {spec!r} names no USB serial number: write serial:<number>"
                    " as `grasper devices list` prints it"
                )
        return self

    @property
    def rigs(self) -> tuple[RigName, ...]:
        """The rigs this server runs: the simulated one always, plus the configured one."""
        return ("sim",) if self.rig == "sim" else ("sim", self.rig)

    @classmethod
    def settings_customise_sources(
        cls,
        settings_cls: type[BaseSettings],
        init_settings: PydanticBaseSettingsSource,
        env_settings: PydanticBaseSettingsSource,
        dotenv_settings: PydanticBaseSettingsSource,
        file_secret_settings: PydanticBaseSettingsSource,
    ) -> tuple[PydanticBaseSettingsSource, ...]:
        named = os.environ.get(CONFIG_ENV)
        if named and not Path(named).is_file():
            raise FileNotFoundError(f"config file {named} (from {CONFIG_ENV}) does not exist")
        config_file = Path(named) if named else DEFAULT_CONFIG_FILE
        return (
            init_settings,
            env_settings,
            TomlConfigSettingsSource(settings_cls, toml_file=config_file),
        )
