// The trial view's tables: summary and success criteria, settings, and the phases (one
// trial: start and duration; several: each trial's durations and the differences).
import { roman } from "/static/palette.js";

// sim/episode.py's placement criteria: within 1 cm of the target in x-y, resting within 3 mm.
const SUCCESS_RADIUS_M = 0.01;
const REST_TOLERANCE_M = 0.003;

const esc = (s) => String(s ?? "").replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
const num = (v, digits = 1) => (v == null || Number.isNaN(v) ? "–" : Number(v).toFixed(digits));
const sign = (v) => (v == null ? "–" : `${v >= 0 ? "+" : ""}${v.toFixed(1)}`);

export function objectName(trial) {
  const obj = trial?.config?.request?.object;
  if (typeof obj === "string") return obj;
  return obj ? `${obj.shape} ${obj.size.map((s) => s * 100).join("×")} cm ${obj.mass_kg} kg` : "";
}

function table(head, rows) {
  return `<thead><tr>${head.map((h) => `<th scope="col">${h}</th>`).join("")}</tr></thead>` +
    `<tbody>${rows.map((r) => `<tr>${r.map((c, i) => (i === 0 ? `<th scope="row">${c}</th>` : `<td>${c}</td>`)).join("")}</tr>`).join("")}</tbody>`;
}

function criteria(trial) {
  const s = trial.summary;
  const target = trial.config?.request?.target_position;
  const pos = s?.final_object_position;
  if (!s || !pos || !target) return { reached: s ? s.final_phase === 9 : null, miss: null, rest: null };
  return {
    reached: s.final_phase === 9,
    miss: Math.hypot(pos[0] - target[0], pos[1] - target[1]),
    rest: Math.abs(pos[2] - target[2]),
  };
}

const mark = (ok) => (ok == null ? "–" : ok ? "✓" : "✗");

export function summaryTable(runs) {
  const trials = runs.map((r) => r.data.trial).filter(Boolean);
  const col = (fn) => trials.map((t) => fn(t, t.summary, criteria(t)));
  const rows = [
    ["status", ...col((t) => `<span class="status-${t.status}">${t.status}</span>`)],
    ["success", ...col((t, s) => (s ? mark(s.success) : "–"))],
    ["reached phase IX", ...col((t, s, c) => mark(c.reached))],
    [`x-y miss (≤ ${SUCCESS_RADIUS_M * 100} cm)`, ...col((t, s, c) => (c.miss == null ? "–" : `${num(c.miss * 100, 2)} cm ${mark(c.miss <= SUCCESS_RADIUS_M)}`))],
    [`rest height (≤ ${REST_TOLERANCE_M * 1000} mm)`, ...col((t, s, c) => (c.rest == null ? "–" : `${num(c.rest * 1000, 1)} mm ${mark(c.rest <= REST_TOLERANCE_M)}`))],
    ["final object (m)", ...col((t, s) => (s?.final_object_position ? s.final_object_position.map((v) => num(v, 3)).join(", ") : "–"))],
    ["peak F1, F2, F3 (N)", ...col((t, s) => (s ? s.max_forces_n.map((v) => num(v)).join(", ") : "–"))],
    ["peak muscle (psig)", ...col((t, s) => num(s?.max_muscle_pressure_psig))],
    ["sim time (s)", ...col((t, s) => num(s?.duration_s))],
    ["wall time (s)", ...col((t, s) => num(s?.wall_time_s))],
    ["reason", ...col((t) => esc(t.reason || ""))],
  ];
  return table(["", ...trials.map((t) => `#${t.id}`)], rows);
}

// "force-cap (closing speed mm s 2)": the recorded mode with the parameters it used.
function graspMode(mode) {
  if (!mode) return "original";
  const params = Object.entries(mode).filter(([k]) => k !== "name").map(([k, v]) => `${k.replaceAll("_", " ")} ${v}`);
  return params.length ? `${mode.name} (${params.join(", ")})` : mode.name;
}

export function settingsTable(runs) {
  const trials = runs.map((r) => r.data.trial).filter(Boolean);
  const req = (t) => t.config?.request || {};
  const opt = (t) => req(t).options || {};
  const vec = (v) => (v ? v.map((x) => num(x, 3)).join(", ") : "default");
  const rows = [
    ["rig", ...trials.map((t) => t.rig)],
    ["object", ...trials.map((t) => esc(objectName(t)))],
    ["object position (m)", ...trials.map((t) => vec(req(t).object_position))],
    ["target position (m)", ...trials.map((t) => vec(req(t).target_position))],
    ["start position (m)", ...trials.map((t) => vec(opt(t).start_position))],
    ["controller", ...trials.map((t) => esc(req(t).controller ?? "grasper"))],
    ["grasp mode", ...trials.map((t) => esc(graspMode(t.config?.grasp_mode)))],
    ["seed", ...trials.map((t) => req(t).seed ?? "–")],
    ["real time", ...trials.map((t) => mark(req(t).realtime))],
    ["pneumatics", ...trials.map((t) => mark(opt(t).pneumatics ?? true))],
    ["time limit (s)", ...trials.map((t) => num(opt(t).max_duration_s ?? 120, 0))],
    ["weights", ...trials.map((t) => esc((t.config?.controller?.weights_sha256 || "").slice(0, 12)))],
    ["started at", ...trials.map((t) => esc(t.started_at || "–"))],
  ];
  return table(["", ...trials.map((t) => `#${t.id}`)], rows);
}

// One trial: number, roman numeral, name, start, duration. Several: durations side by side
// and each trial's difference from the first.
export function phaseTable(runs, phaseNames) {
  const name = (k) => phaseNames[k - 1] || "";
  if (runs.length === 1) {
    const spans = runs[0].data.phaseSpans();
    if (!spans.length) return "";
    return table(["#", "phase", "name", "start (s)", "duration (s)"], spans.map((p) =>
      [p.phase, roman(p.phase), name(p.phase), num(p.start_t), num(p.end_t - p.start_t)]));
  }
  const durations = runs.map((r) => {
    const d = {};
    for (const p of r.data.phaseSpans()) d[p.phase] = (d[p.phase] || 0) + (p.end_t - p.start_t);
    return d;
  });
  const ids = runs.map((r) => `#${r.data.id}`);
  const head = ["#", "phase", "name", ...ids.map((i) => `${i} (s)`), ...ids.slice(1).map((i) => `${i} − ${ids[0]} (s)`)];
  const rows = [];
  for (let k = 1; k <= 9; k++) {
    const vals = durations.map((d) => d[k]);
    if (vals.every((v) => v == null)) continue;
    rows.push([k, roman(k), name(k), ...vals.map((v) => num(v)),
      ...vals.slice(1).map((v) => (v == null || vals[0] == null ? "–" : sign(v - vals[0])))]);
  }
  const totals = durations.map((d) => Object.values(d).reduce((a, b) => a + b, 0));
  rows.push(["", "total", "", ...totals.map((v) => num(v)), ...totals.slice(1).map((v) => sign(v - totals[0]))]);
  return table(head, rows);
}
