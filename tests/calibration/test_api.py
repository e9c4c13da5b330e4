"""The calibration API on a real server: profiles from CSV/JSON, activation, bad input."""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest

from harness.server_process import ServerProcess
from tests.calibration.synthetic import jaw_csv, jaw_rows, muscle_csv, muscle_rows

TOKEN = "calibration-secret"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
CSV = {**AUTH, "Content-Type": "text/csv"}


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    proc = ServerProcess(tmp_path_factory.mktemp("cal") / "log.sqlite", "--token", TOKEN).start()
    yield proc
    proc.stop()


@pytest.fixture
def client(server: ServerProcess) -> Iterator[httpx.Client]:
    with server.client() as c:
        yield c


def test_the_paper_profiles_ship_and_are_active(client: httpx.Client) -> None:
    listed = {p["id"]: p for p in client.get("/calibrations").json()}
    assert {"paper-eq7", "paper-eq9"} <= listed.keys()
    active = client.get("/calibrations/active").json()
    assert active["jaw"]["id"] == "paper-eq7" and active["muscle"]["id"] == "paper-eq9"
    assert active["jaw"]["fit"]["coefficients"]["c6"] == 5.4641


def test_a_jaw_csv_becomes_a_profile(client: httpx.Client) -> None:
    body = jaw_csv(jaw_rows())
    refused = client.post("/calibrations/jaw", content=body, headers={"Content-Type": "text/csv"})
    assert refused.status_code == 401
    created = client.post("/calibrations/jaw?note=lab%20A", content=body, headers=CSV)
    assert created.status_code == 201, created.text
    profile = created.json()
    assert profile["kind"] == "jaw" and profile["note"] == "lab A" and not profile["active"]
    stats = profile["statistics"]
    assert [c["name"] for c in stats["coefficients"]] == ["c1", "c2", "c3", "c4", "c5", "c6"]
    assert {"estimate", "std_error", "t", "p_value", "ci_low", "ci_high"} <= stats["coefficients"][
        0
    ].keys()
    assert stats["r_squared"] > 0.999 and len(stats["comparison"]) == 3
    assert len(profile["data"]) == len(jaw_rows())
    again = client.get(f"/calibrations/{profile['id']}").json()
    assert again["fit"] == profile["fit"]
    for name in ("fit", "residuals", "stiffness"):
        svg = client.get(f"/calibrations/{profile['id']}/figures/{name}.svg")
        assert svg.status_code == 200 and svg.headers["content-type"] == "image/svg+xml"
        assert svg.text.lstrip().startswith("<?xml") and "<svg" in svg.text
    assert "no figure 'bode'" in client.get(f"/calibrations/{profile['id']}/figures/bode.svg").text
    paper = client.get("/calibrations/paper-eq7/figures/fit.svg")
    assert paper.status_code == 422 and "holds no measurements" in paper.json()["message"]


def test_json_rows_and_the_preview(client: httpx.Client) -> None:
    before = client.get("/calibrations").json()
    rows = muscle_rows(noise_mm=0.3)
    assert client.post("/calibrations/muscle/preview", json=rows).status_code == 401
    preview = client.post("/calibrations/muscle/preview?figures=true", json=rows, headers=AUTH)
    assert preview.status_code == 200, preview.text
    assert set(preview.json()["figures"]) == {"fit", "residuals"}
    assert preview.json()["statistics"]["valid_range_mm"][1] > 17
    assert client.get("/calibrations").json() == before  # nothing stored
    created = client.post(
        "/calibrations/muscle?activate=true",
        json={"rows": muscle_rows(noise_mm=0.3), "note": "sweep 1"},
        headers=AUTH,
    )
    assert created.status_code == 201, created.text
    profile = created.json()
    assert profile["active"] and profile["note"] == "sweep 1"
    assert client.get("/calibrations/active").json()["muscle"]["id"] == profile["id"]
    back = client.post("/calibrations/paper-eq9/activate", headers=AUTH)
    assert back.status_code == 200 and back.json()["active"]


@pytest.mark.parametrize(
    ("path", "body", "content_type", "message"),
    [
        ("jaw", "", "text/csv", "the file is empty"),
        ("jaw", "pressure_psig,indentation_mm,force_n\n", "text/csv", "no data rows"),
        (
            "jaw",
            "pressure_psig,indentation_mm,force_n\n1,0,1\n1,1,2\n1,2,3\n1,3,4\n",
            "text/csv",
            "1 pressure",
        ),
        (
            "jaw",
            jaw_csv([{**r, "indentation_mm": r["indentation_mm"] / 1000} for r in jaw_rows()]),
            "text/csv",
            "look like metres",
        ),
        ("jaw", jaw_csv(jaw_rows()).replace(",0.0,", ",nan,", 1), "text/csv", "not a finite"),
        ("jaw", "pressure,indentation_mm,force_n\n1,2,3\n", "text/csv", "gives no unit"),
        (
            "muscle",
            muscle_csv([{**r, "diameter_mm": 200 - r["diameter_mm"]} for r in muscle_rows()]),
            "text/csv",
            "do not decrease",
        ),
        ("muscle", muscle_csv(muscle_rows(top_psig=2.0)), "text/csv", "5 pressure steps"),
        ("muscle", '{"pressure_psig": [1]}', "application/json", "list of row objects"),
        ("muscle", "{not json", "application/json", "invalid JSON"),
        ("muscle", "a,b", "application/xml", "unsupported content type"),
    ],
    ids=[
        "empty",
        "header_only",
        "one_pressure",
        "metres",
        "nan",
        "no_unit",
        "not_decreasing",
        "too_few",
        "json_shape",
        "json_syntax",
        "content_type",
    ],
)
def test_bad_data_are_422_naming_the_problem_and_store_nothing(
    client: httpx.Client, path: str, body: str, content_type: str, message: str
) -> None:
    before = client.get("/calibrations").json()
    active = client.get("/calibrations/active").json()
    r = client.post(
        f"/calibrations/{path}", content=body, headers={**AUTH, "Content-Type": content_type}
    )
    assert r.status_code == 422, r.text
    # Malformed JSON is refused by the server's request guard before any route, in the one
    # shape every endpoint shares; the rest is the calibration's own check.
    malformed = content_type == "application/json" and message == "invalid JSON"
    assert r.json()["error"] == ("validation_error" if malformed else "invalid_calibration")
    assert message in r.json()["message"]
    assert client.get("/calibrations").json() == before
    assert client.get("/calibrations/active").json() == active


def test_unknown_profiles_are_404(client: httpx.Client) -> None:
    assert client.get("/calibrations/nope").status_code == 404
    r = client.post("/calibrations/nope/activate", headers=AUTH)
    assert r.status_code == 404 and r.json()["error"] == "profile_not_found"


def test_openapi_documents_the_calibration_endpoints(client: httpx.Client) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    for p in (
        "/calibrations",
        "/calibrations/active",
        "/calibrations/{kind}",
        "/calibrations/{profile_id}",
        "/calibrations/{profile_id}/activate",
    ):
        assert p in paths, p
    assert "text/csv" in paths["/calibrations/{kind}"]["post"]["requestBody"]["content"]


def test_the_calibration_runs_are_documented_and_their_commands_need_the_token(
    client: httpx.Client,
) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    for base, key in (
        ("/calibrations/jaw/runs", "run_id"),
        ("/calibrations/muscle/sweeps", "sweep_id"),
    ):
        assert "post" in paths[base] and "get" in paths[f"{base}/{{{key}}}"]
        for command in ("readings", "pause", "resume", "redo", "abort"):
            assert "post" in paths[f"{base}/{{{key}}}/{command}"], (base, command)
            assert client.post(f"{base}/1/{command}", json={}).status_code == 401
        assert client.post(base, json={}).status_code == 401
