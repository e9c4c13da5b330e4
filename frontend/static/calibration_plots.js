// The calibration wizard's plots on the dashboard's charts (charts.js, uPlot): a profile's
// data and fitted curves, residuals, and for the jaw the derived stiffness k = dF/dl. Each
// plot is drawn from the fit JSON (statistics.plots), so zoom, hover read-out and PNG
// download behave as on the dashboard.
import { Chart } from "/static/charts.js";
import { MUSCLE_COLOUR, NEURON_COLOURS } from "/static/palette.js";

const colour = (i) => NEURON_COLOURS[i % NEURON_COLOURS.length];
const ZERO = { value: 0, label: "0" };

// Groups of series that share an x column each ({x, ys: {key: values}}) as uPlot's aligned
// columns: every point of every group is a row (repeated x kept, as repeats are data), sorted
// by x, with nulls for the other groups' series (lines span them, points skip them).
function aligned(groups) {
  const rows = groups.flatMap(({ x, ys }) => x.map((v, i) => ({ x: v, ys, i })));
  rows.sort((a, b) => a.x - b.x);
  const columns = { t: rows.map((r) => r.x) };
  for (const key of groups.flatMap(({ ys }) => Object.keys(ys))) {
    columns[key] = rows.map((r) => (key in r.ys ? r.ys[key][r.i] : null));
  }
  return { col: (key) => columns[key] };
}

const psig = (p) => `${p} psig`;

// A margin of 2% of the shown span either side of x: uPlot draws from the first index of the
// largest shown x, so without it repeated readings at the right edge would be left out.
function padded(min, max) {
  const pad = max > min ? (max - min) * 0.02 : 0.5;
  return [min - pad, max + pad];
}

const xAxis = (label, legend, digits) => ({ label, legend, digits, range: (u, min, max) => padded(min, max) });

function jawPlots(profile) {
  const plots = profile.statistics.plots;
  const rows = profile.data;
  const curves = plots.curves;
  const at = (p) => rows.filter((r) => Math.abs(r.pressure_psig - p) < 1e-9);
  const measured = curves.map((c, i) => ({ x: at(c.pressure_psig).map((r) => r.indentation_mm), ys: { [`data${i}`]: at(c.pressure_psig).map((r) => r.force_n) } }));
  const fitted = { x: plots.indentation_mm, ys: Object.fromEntries(curves.map((c, i) => [`fit${i}`, c.force_n])) };
  const stiffness = { x: plots.indentation_mm, ys: Object.fromEntries(curves.map((c, i) => [`k${i}`, c.stiffness_n_per_mm])) };
  const residuals = (x) => [{ x, ys: { residual: plots.residuals_n } }];
  const indentation = xAxis("indentation l (mm)", "l (mm)", 3);
  return [
    {
      id: "fit", title: "Jaw force: data and fit", axes: { x: indentation, y: "force F (N)" },
      data: aligned([...measured, fitted]),
      traces: curves.flatMap((c, i) => [
        { key: `data${i}`, label: `${psig(c.pressure_psig)} data`, colour: colour(i), points: true },
        { key: `fit${i}`, label: `${psig(c.pressure_psig)} fit`, colour: colour(i), spanGaps: true },
      ]),
    },
    {
      id: "residuals-indentation", title: "Residuals against indentation", axes: { x: indentation, y: "residual (N)" },
      threshold: ZERO, data: aligned(residuals(rows.map((r) => r.indentation_mm))),
      traces: [{ key: "residual", label: "residual (N)", colour: MUSCLE_COLOUR, points: true }],
    },
    {
      id: "residuals-pressure", title: "Residuals against pressure",
      axes: { x: xAxis("pressure P (psig)", "P (psig)", 2), y: "residual (N)" },
      threshold: ZERO, data: aligned(residuals(rows.map((r) => r.pressure_psig))),
      traces: [{ key: "residual", label: "residual (N)", colour: MUSCLE_COLOUR, points: true }],
    },
    {
      id: "stiffness", title: "Jaw stiffness k = dF/dl", axes: { x: indentation, y: "k (N/mm)" },
      data: aligned([stiffness]),
      traces: curves.map((c, i) => ({ key: `k${i}`, label: psig(c.pressure_psig), colour: colour(i) })),
    },
  ];
}

function musclePlots(profile) {
  const { steps, polynomial, monotone } = profile.statistics.plots;
  const contraction = xAxis("radial contraction dr (mm)", "dr (mm)", 3);
  return [
    {
      id: "fit", title: "Closure muscle: data and fits", axes: { x: contraction, y: "pressure P (psig)" },
      data: aligned([
        { x: steps.contraction_mm, ys: { steps: steps.pressure_psig } },
        { x: polynomial.contraction_mm, ys: { polynomial: polynomial.pressure_psig } },
        { x: monotone.contraction_mm, ys: { monotone: monotone.pressure_psig } },
      ]),
      traces: [
        { key: "steps", label: "step means", colour: MUSCLE_COLOUR, points: true },
        { key: "polynomial", label: "Eq. 9 fit", colour: colour(3), spanGaps: true },
        { key: "monotone", label: "monotone", colour: colour(2), spanGaps: true },
      ],
    },
    {
      id: "residuals", title: "Residuals of the Eq. 9 fit", axes: { x: contraction, y: "residual (psig)" },
      threshold: ZERO, data: aligned([{ x: steps.contraction_mm, ys: { residual: steps.residuals_psig } }]),
      traces: [{ key: "residual", label: "residual (psig)", colour: MUSCLE_COLOUR, points: true }],
    },
  ];
}

// Replaces the content of box with one chart per plot of the profile; returns the charts.
export function drawPlots(box, profile) {
  const plots = profile.kind === "jaw" ? jawPlots(profile) : musclePlots(profile);
  const name = profile.id || `${profile.kind}-draft`;
  box.replaceChildren();
  return plots.map((plot, k) => {
    const el = document.createElement("figure");
    el.className = "panel";
    el.id = `plot-${plot.id}`;
    el.dataset.name = plot.id;
    el.innerHTML = `<figcaption>${plot.title}<button type="button" class="png" title="download this plot as PNG">PNG</button></figcaption><div class="chart"></div>`;
    box.append(el);
    const panel = { ...plot, traces: () => plot.traces.map((t) => ({ scale: "y", ...t })) };
    const view = {
      runs: () => [{ data: plot.data }], bands: () => [], selected: null, syncKey: `calibration-${k}`,
      onCursor: () => {}, caption: () => name, fileStem: () => `calibration-${name}`,
    };
    const chart = new Chart(panel, el, view);
    chart.build();
    return chart;
  });
}
