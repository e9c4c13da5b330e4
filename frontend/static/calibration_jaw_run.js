// The jaw indentation run on a rig, point by point: on the sim rig the simulated load tester
// measures each point; on the virtual and hardware rigs the regulator holds the jaws at the
// point's pressure and the operator types the load tester's force. Pause, resume, redo a
// point or a pressure, abort; progress, the held and live jaw pressure throughout.
import { $, FINAL, command, el, fmt, startRun } from "/static/calibration_common.js";

const RUNS = "/calibrations/jaw/runs";
let runId = null;
let onStored = async () => {};
let shown = null; // the run whose stored profile is on show

function numbers(text) {
  return text.split(/[\s,;]+/).filter((v) => v !== "").map(Number);
}

function renderStep(run) {
  const box = $("jaw-step");
  const waiting = run.status === "waiting_for_readings";
  box.hidden = FINAL.includes(run.status) || run.source !== "operator";
  const held = run.held_psig === null ? "settling…" : `${fmt(run.held_psig, 3)} psig measured`;
  $("jaw-step-text").textContent = `Point ${run.step + 1} of ${run.steps}: jaws at ${run.setpoint_psig} psig (${held}); indent to ${run.depth_mm} mm on the load tester${waiting ? " and enter the force" : ""}.`;
  box.dataset.held = run.held_psig ?? "";
  box.dataset.depth = run.depth_mm;
  $("jaw-run-submit").disabled = !waiting;
  const inputs = $("jaw-operator-inputs");
  if (inputs.dataset.key !== `${run.id}:${run.step}:${waiting}`) {
    inputs.dataset.key = `${run.id}:${run.step}:${waiting}`;
    inputs.replaceChildren(...Array.from({ length: run.repeats }, () => el("input", undefined, { type: "number", step: "any", min: "0", class: "reading" })));
  }
}

function renderTable(run) {
  const table = $("jaw-run-table");
  table.replaceChildren(el("tr"));
  for (const h of ["point", "psig", "mm", "force (N)"]) table.rows[0].append(el("th", h));
  run.point_readings.forEach((readings, i) => {
    const p = run.pressures_psig[Math.floor(i / run.depths_mm.length)];
    const d = run.depths_mm[i % run.depths_mm.length];
    const forces = readings === null ? "" : readings.length ? readings.map((r) => r.force_n.toFixed(3)).join(", ") : "not engaged";
    const tr = el("tr", undefined, { class: i === run.step && !FINAL.includes(run.status) ? "current" : "" });
    for (const v of [i, p, d, forces]) tr.append(el("td", String(v)));
    table.append(tr);
  });
}

function render(run) {
  $("jaw-run-live").hidden = false;
  $("jaw-run-progress").value = run.progress;
  const live = run.live_pressure_psig === null ? "" : ` · live ${fmt(run.live_pressure_psig, 3)} psig`;
  const paused = run.paused && run.status !== "paused" ? " (paused)" : "";
  let text = `${run.status}${paused} · point ${run.step + 1} of ${run.steps} · ${run.readings.length} readings${live}`;
  if (run.jaw_profile) text += ` · jaw ${run.jaw_profile}`;
  if (run.message) text += ` · ${run.message}`;
  if (run.profile_id) text += ` · stored as ${run.profile_id}`;
  $("jaw-run-status").textContent = text;
  const over = FINAL.includes(run.status);
  $("jaw-run").disabled = !over;
  $("jaw-run-controls").hidden = over;
  renderStep(run);
  renderTable(run);
  if (run.status === "finished" && run.profile_id && shown !== run.id) { shown = run.id; onStored(run.profile_id); }
}

async function start() {
  const plan = {
    rig: $("jaw-run-rig").value,
    pressures_psig: numbers($("jaw-run-pressures").value),
    depth_mm: Number($("jaw-run-depth").value),
    step_mm: Number($("jaw-run-step-size").value),
    repeats: Number($("jaw-run-repeats").value),
  };
  if ($("jaw-run-settle").value !== "") plan.settle_s = Number($("jaw-run-settle").value);
  runId = (await startRun(RUNS, plan, render, $("jaw-run-error"))) ?? runId;
}

function send(action, payload) {
  return command(`${RUNS}/${runId}/${action}`, render, $("jaw-run-error"), payload);
}

export function initJawRun(stored) {
  onStored = stored;
  $("jaw-run").addEventListener("click", start);
  $("jaw-run-pause").addEventListener("click", () => send("pause"));
  $("jaw-run-resume").addEventListener("click", () => send("resume"));
  $("jaw-run-abort").addEventListener("click", () => send("abort"));
  $("jaw-run-redo-point").addEventListener("click", () => send("redo", { point: Number($("jaw-run-redo-point-index").value) }));
  $("jaw-run-redo-pressure").addEventListener("click", () => send("redo", { pressure_psig: Number($("jaw-run-redo-pressure-value").value) }));
  $("jaw-run-submit").addEventListener("click", () => send("readings", { forces_n: [...document.querySelectorAll("#jaw-operator-inputs input")].map((i) => Number(i.value)) }));
}
