"""Settings: loopback by default, refusal without a token elsewhere, file < env < CLI."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import ValidationError
from typer.testing import CliRunner

from cli.main import app
from server.settings import CONFIG_ENV, ServerSettings, is_loopback


def test_defaults_bind_loopback_with_the_sim_rig(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.chdir(tmp_path)
    s = ServerSettings()
    assert (s.host, s.port, s.rig, s.rigs, s.token) == ("127.0.0.1", 8000, "sim", ("sim",), None)
    assert s.db == Path("data/grasper.sqlite")


@pytest.mark.parametrize("host", ["0.0.0.0", "192.168.1.20", "::", "example.org"])
def test_non_loopback_without_token_is_refused(host: str) -> None:
    with pytest.raises(ValidationError, match="needs an access token"):
        ServerSettings(host=host)
    assert ServerSettings(host=host, token="s3cret-token").host == host


def test_loopback_forms() -> None:
    assert all(is_loopback(h) for h in ("127.0.0.1", "127.8.0.1", "::1", "localhost"))
    assert not any(is_loopback(h) for h in ("0.0.0.0", "10.0.0.1", "localhost.evil"))


def test_hardware_needs_both_ports_and_short_tokens_are_refused() -> None:
    with pytest.raises(ValidationError, match="both serial ports"):
        ServerSettings(rig="hardware", gantry_port="/dev/ttyUSB0")
    s = ServerSettings(rig="hardware", gantry_port="/dev/ttyUSB0", regulator_port="/dev/ttyACM0")
    assert s.rigs == ("sim", "hardware")
    with pytest.raises(ValidationError, match="at least 8"):
        ServerSettings(token="abc")


def test_config_file_then_environment_then_arguments(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    config = tmp_path / "lab.toml"
    config.write_text('rig = "virtual"\nport = 9100\ndb = "/tmp/lab.sqlite"\n')
    monkeypatch.setenv(CONFIG_ENV, str(config))
    s = ServerSettings()
    assert (s.rig, s.port, s.db) == ("virtual", 9100, Path("/tmp/lab.sqlite"))
    monkeypatch.setenv("GRASPER_PORT", "9200")
    assert ServerSettings().port == 9200
    assert ServerSettings(port=9300).port == 9300
    monkeypatch.setenv(CONFIG_ENV, str(tmp_path / "missing.toml"))
    with pytest.raises(FileNotFoundError, match=r"missing\.toml"):
        ServerSettings()


def test_serve_refuses_an_open_bind_without_token_with_a_clear_message(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["serve", "--host", "0.0.0.0", "--db", str(tmp_path / "x")])
    assert result.exit_code == 2
    assert "refusing to bind 0.0.0.0" in result.output
    assert not (tmp_path / "x").exists()
