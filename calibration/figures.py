"""SVG figures of a calibration profile: data with fitted curves, residuals, derived stiffness.

Drawn from a profile (or a draft of one): its ``data`` rows and the curves in
``statistics.plots``. matplotlib's object API is used without pyplot, so figures can be
drawn from any thread of the server at once.
"""

from __future__ import annotations

import io
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from calibration.errors import DataError

COLOURS = ("#1565c0", "#2e7d32", "#c62828", "#6a1b9a", "#ef6c00", "#00838f", "#5d4037")


def _svg(draw: Callable[[Any], None], panels: int = 1) -> str:
    from matplotlib.backends.backend_svg import FigureCanvasSVG
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4 * panels, 4.2), layout="constrained")
    FigureCanvasSVG(fig)
    draw(fig)
    out = io.StringIO()
    fig.savefig(out, format="svg")
    return out.getvalue()


def _columns(data: list[Mapping[str, float]], *names: str) -> list[np.ndarray]:
    return [np.array([row[n] for row in data], dtype=float) for n in names]


def _jaw_fit(profile: Mapping[str, Any]) -> Callable[[Any], None]:
    plots = profile["statistics"]["plots"]
    p, l_, f = _columns(profile["data"], "pressure_psig", "indentation_mm", "force_n")

    def draw(fig: Any) -> None:
        ax = fig.add_subplot()
        for i, curve in enumerate(plots["curves"]):
            colour = COLOURS[i % len(COLOURS)]
            at = np.isclose(p, curve["pressure_psig"])
            ax.plot(l_[at], f[at], "o", ms=3, color=colour, alpha=0.6)
            label = f"{curve['pressure_psig']:g} psig"
            ax.plot(plots["indentation_mm"], curve["force_n"], "-", color=colour, label=label)
        ax.set(xlabel="indentation l (mm)", ylabel="force F (N)", title="Jaw force: data and fit")
        ax.legend(fontsize=7, ncols=2)

    return draw


def _jaw_residuals(profile: Mapping[str, Any]) -> Callable[[Any], None]:
    residuals = np.array(profile["statistics"]["plots"]["residuals_n"])
    p, l_ = _columns(profile["data"], "pressure_psig", "indentation_mm")

    def draw(fig: Any) -> None:
        left, right = fig.subplots(1, 2, sharey=True)
        for ax, x, name in ((left, l_, "indentation l (mm)"), (right, p, "pressure P (psig)")):
            ax.axhline(0.0, color="#888", lw=0.8)
            ax.plot(x, residuals, "o", ms=3, color=COLOURS[0], alpha=0.7)
            ax.set(xlabel=name)
        left.set(ylabel="residual (N)", title="Residuals against indentation")
        right.set(title="Residuals against pressure")

    return draw


def _jaw_stiffness(profile: Mapping[str, Any]) -> Callable[[Any], None]:
    plots = profile["statistics"]["plots"]

    def draw(fig: Any) -> None:
        ax = fig.add_subplot()
        for i, curve in enumerate(plots["curves"]):
            ax.plot(
                plots["indentation_mm"],
                curve["stiffness_n_per_mm"],
                color=COLOURS[i % len(COLOURS)],
                label=f"{curve['pressure_psig']:g} psig",
            )
        ax.set(xlabel="indentation l (mm)", ylabel="k = dF/dl (N/mm)", title="Jaw stiffness")
        ax.legend(fontsize=7, ncols=2)

    return draw


def _muscle_fit(profile: Mapping[str, Any]) -> Callable[[Any], None]:
    plots = profile["statistics"]["plots"]
    steps, poly, mono = plots["steps"], plots["polynomial"], plots["monotone"]

    def draw(fig: Any) -> None:
        ax = fig.add_subplot()
        ax.plot(
            steps["contraction_mm"],
            steps["pressure_psig"],
            "o",
            color=COLOURS[0],
            label="step means",
        )
        ax.plot(
            poly["contraction_mm"], poly["pressure_psig"], "-", color=COLOURS[2], label="Eq. 9 fit"
        )
        ax.plot(
            mono["contraction_mm"], mono["pressure_psig"], "--", color=COLOURS[1], label="monotone"
        )
        ax.set(
            xlabel="radial contraction dr (mm)", ylabel="pressure P (psig)", title="Closure muscle"
        )
        ax.legend(fontsize=8)

    return draw


def _muscle_residuals(profile: Mapping[str, Any]) -> Callable[[Any], None]:
    steps = profile["statistics"]["plots"]["steps"]
    dr = np.array(steps["contraction_mm"])

    def draw(fig: Any) -> None:
        ax = fig.add_subplot()
        ax.axhline(0.0, color="#888", lw=0.8)
        ax.plot(dr, steps["residuals_psig"], "o", color=COLOURS[0])
        ax.set(xlabel="radial contraction dr (mm)", ylabel="residual (psig)", title="Residuals")

    return draw


FIGURES: dict[str, dict[str, tuple[Callable[[Mapping[str, Any]], Callable[[Any], None]], int]]] = {
    "jaw": {
        "fit": (_jaw_fit, 1),
        "residuals": (_jaw_residuals, 2),
        "stiffness": (_jaw_stiffness, 1),
    },
    "muscle": {"fit": (_muscle_fit, 1), "residuals": (_muscle_residuals, 1)},
}


def figure_svg(profile: Mapping[str, Any], name: str) -> str:
    """One named figure of a profile as SVG text; ``DataError`` if it has none of that name."""
    kinds = FIGURES.get(profile["kind"], {})
    if name not in kinds:
        raise DataError(
            f"no figure {name!r} for a {profile['kind']} profile (known: {', '.join(kinds)})"
        )
    if not profile.get("data") or "plots" not in profile.get("statistics", {}):
        raise DataError(f"profile {profile.get('id', 'draft')!r} holds no measurements to plot")
    build, panels = kinds[name]
    return _svg(build(profile), panels)
