// One colour per quantity in every panel: jaw k has the same colour in pressures and forces,
// each command neuron its own, x/y/z theirs. Commanded traces are dashed, measured solid.
export const ROMAN = ["I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX"];
export const JAW_COLOURS = ["#d95f02", "#1b9e77", "#7570b3"];
export const MUSCLE_COLOUR = "#3d3d3d";
export const AXIS_COLOURS = { x: "#1f77b4", y: "#e7298a", z: "#66a61e" };
export const NEURON_COLOURS = [
  "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf",
  "#bcbd22", "#393b79", "#637939", "#843c39",
];
export const COMMANDED_DASH = [6, 4];
// Line styles of the trials of a comparison: the first solid, then dashed, dotted, dash-dot.
export const RUN_DASHES = [null, [10, 5], [2, 3], [10, 3, 2, 3]];
export const GRIP_FORCE_N = 15;

export function roman(phase) { return ROMAN[phase - 1] || String(phase); }

export function pretty(name) { return name.replaceAll("_", " "); }
