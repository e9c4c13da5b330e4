// The panels of the trial view (the paper's Fig. 7 and Fig. 9): which columns, which axes.
import {
  AXIS_COLOURS, COMMANDED_DASH, GRIP_FORCE_N, JAW_COLOURS, MUSCLE_COLOUR, NEURON_COLOURS, pretty,
} from "/static/palette.js";

const measured = (key, label, colour, scale = "y") => ({ key, label, colour, scale, commanded: false });
const commanded = (key, label, colour, scale = "y") => ({ key, label, colour, scale, commanded: true });

export const PANELS = [
  {
    id: "command",
    title: "Command neurons (Fig. 7)",
    axes: { y: "activity" },
    range: { y: [0, 1.05] },
    traces: (data) => data.commandNeurons.map((n, i) => measured(`a:${n}`, pretty(n), NEURON_COLOURS[i])),
  },
  {
    id: "position",
    title: "Gantry position (Fig. 9A)",
    axes: { y: "x, y (m)", z: "z (m)" },
    traces: () => [
      measured("x_g", "x", AXIS_COLOURS.x), measured("y_g", "y", AXIS_COLOURS.y),
      measured("z_g", "z", AXIS_COLOURS.z, "z"),
      commanded("x_c", "x command", AXIS_COLOURS.x), commanded("y_c", "y command", AXIS_COLOURS.y),
      commanded("z_c", "z command", AXIS_COLOURS.z, "z"),
    ],
  },
  {
    id: "radial",
    title: "Radial contraction (Fig. 9B)",
    axes: { y: "contraction (mm)" },
    traces: () => [
      measured("contraction_mm", "contraction", MUSCLE_COLOUR),
      commanded("jaw_c", "Jaw_c command", MUSCLE_COLOUR),
    ],
  },
  {
    id: "pressures",
    title: "Pressures",
    axes: { y: "pressure (psig)" },
    traces: () => [
      measured("p_muscle", "muscle", MUSCLE_COLOUR),
      ...JAW_COLOURS.map((c, i) => measured(`p_jaw${i + 1}`, `jaw ${i + 1}`, c)),
    ],
  },
  {
    id: "forces",
    title: "Jaw forces (Fig. 9C)",
    axes: { y: "force (N)" },
    range: { y: [0, GRIP_FORCE_N + 2] },
    threshold: { value: GRIP_FORCE_N, label: `${GRIP_FORCE_N} N grip threshold` },
    traces: () => JAW_COLOURS.map((c, i) => measured(`f${i + 1}`, `F${i + 1} (jaw ${i + 1})`, c)),
  },
  {
    id: "neurons",
    title: "Selected neurons",
    axes: { y: "activity" },
    range: { y: [0, 1.05] },
    traces: (data, selected) => selected.map((n, i) =>
      measured(`a:${n}`, pretty(n), NEURON_COLOURS[(i + 3) % NEURON_COLOURS.length])),
  },
];

export { COMMANDED_DASH };
