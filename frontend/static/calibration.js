// The calibration wizard: measurements in (file or typed table), fit, figures, save, activate;
// and the closure-muscle sweep on a rig, step by step. Talks to /calibrations only.
import { $, api, command, el, fmt, startRun, token } from "/static/calibration_common.js";
import { initJawRun } from "/static/calibration_jaw_run.js";
import { drawPlots } from "/static/calibration_plots.js";


const COLUMNS = {
  jaw: ["pressure_psig", "indentation_mm", "force_n", "repeat"],
  muscle: ["pressure_psig", "diameter_mm"],
};
const HINTS = {
  jaw: "CSV header: pressure_psig, indentation_mm, force_n, optional repeat (other units such as pressure_kpa or indentation_m are converted).",
  muscle: "CSV header: pressure_psig, diameter_mm, one row per reading (three per pressure step in the paper's protocol).",
};
let upload = null; // {text, type}: the file as sent, until the table is edited
let sweepId = null;

function kind() { return $("kind").value; }

// ------------------------------------------------------------------ the data table

function buildTable(rows = []) {
  const cols = COLUMNS[kind()];
  const head = $("data-table").tHead;
  head.replaceChildren(el("tr"));
  for (const c of cols) head.rows[0].append(el("th", c));
  $("data-table").tBodies[0].replaceChildren();
  for (const row of rows) addRow(row);
  if (!rows.length) for (let i = 0; i < 3; i++) addRow({});
  $("format-hint").textContent = HINTS[kind()];
  countRows();
}

function addRow(values) {
  const tr = el("tr");
  for (const c of COLUMNS[kind()]) {
    const input = el("input", undefined, { type: "number", step: "any", "data-col": c });
    if (values[c] !== undefined) input.value = values[c];
    const cell = el("td");
    cell.append(input);
    tr.append(cell);
  }
  $("data-table").tBodies[0].append(tr);
}

function tableRows() {
  const rows = [];
  for (const tr of $("data-table").tBodies[0].rows) {
    const row = {};
    let filled = 0;
    for (const input of tr.querySelectorAll("input")) {
      if (input.value !== "") { row[input.dataset.col] = Number(input.value); filled++; }
    }
    if (filled) rows.push(row);
  }
  // A repeat column is optional, but all rows or none must have one.
  if (kind() !== "jaw" || !rows.some((r) => "repeat" in r)) return rows;
  return rows.map((r) => ({ repeat: 0, ...r }));
}

function countRows() { $("row-count").textContent = `${tableRows().length} rows`; }

function body() {
  if (upload) return { body: upload.text, type: upload.type };
  return { body: JSON.stringify(tableRows()), type: "application/json" };
}

// ------------------------------------------------------------------ fit and plots

function renderFit(profile) {
  const s = profile.statistics;
  $("fit-step").hidden = false;
  const p = s.preview;
  $("preview").textContent = p
    ? `Read ${p.rows} rows: ${p.columns.map((c) => `${c.header} → ${c.quantity}${c.canonical_unit ? ` [${c.canonical_unit}]` : ""}${c.factor !== 1 ? ` ×${c.factor}` : ""}`).join(", ")}; pressures ${p.pressures_psig.join(", ")} psig.`
    : "";
  const table = $("coefficients");
  table.replaceChildren(el("tr"));
  for (const h of ["coefficient", "estimate", "SE", "t", "p", "95% CI"]) table.rows[0].append(el("th", h));
  for (const c of s.coefficients) {
    const tr = el("tr");
    for (const v of [c.name, fmt(c.estimate, 6), fmt(c.std_error, 3), fmt(c.t, 3), fmt(c.p_value, 3),
      `[${fmt(c.ci_low, 5)}, ${fmt(c.ci_high, 5)}]`]) tr.append(el("td", v));
    table.append(tr);
  }
  let summary = `${s.form}. n = ${s.n}, dof = ${s.dof}, RMSE = ${fmt(s.rmse)}, R² = ${fmt(s.r_squared, 6)}, adjusted R² = ${fmt(s.adj_r_squared, 6)}.`;
  if (s.valid_range_mm) {
    summary += ` Valid on 0..${fmt(s.valid_range_mm[1])} mm, ${fmt(s.top_pressure_psig)} psig at its top; monotone inverse RMSE ${fmt(s.monotone.rmse_mm, 3)} mm.`;
  }
  $("fit-summary").textContent = summary;
  $("warnings").replaceChildren(...s.warnings.map((w) => el("li", w)));
  const cmp = $("comparison");
  cmp.replaceChildren();
  if (s.comparison) {
    cmp.append(el("tr"));
    for (const h of ["model", "form", "parameters", "RMSE", "adjusted R²", "AIC", "ΔAIC"]) cmp.rows[0].append(el("th", h));
    for (const r of s.comparison) {
      const tr = el("tr", undefined, { "data-model": r.model });
      const cells = r.error ? [r.model, r.form, r.error] : [r.model, r.form, r.parameters, fmt(r.rmse), fmt(r.adj_r_squared, 6), fmt(r.aic, 5), fmt(r.delta_aic, 4)];
      for (const v of cells) tr.append(el("td", String(v)));
      cmp.append(tr);
    }
  }
  drawPlots($("figures"), profile);
}

async function fit() {
  $("data-error").textContent = "";
  $("save-result").textContent = "";
  try {
    const { body: b, type } = body();
    const draft = await api(`/calibrations/${kind()}/preview`, { method: "POST", body: b, type });
    renderFit(draft);
    return draft;
  } catch (err) {
    $("fit-step").hidden = true;
    $("data-error").textContent = err.message;
    return null;
  }
}

async function save(activate) {
  const note = encodeURIComponent($("note").value);
  try {
    const { body: b, type } = body();
    const profile = await api(`/calibrations/${kind()}?note=${note}&activate=${activate}`, { method: "POST", body: b, type });
    $("save-result").textContent = `Stored as profile ${profile.id}${profile.active ? " (active: trials from now on use it)" : ""}.`;
    await refreshProfiles();
  } catch (err) {
    $("save-result").textContent = `Not stored: ${err.message}`;
  }
}

async function showProfile(id) {
  const profile = await api(`/calibrations/${id}`);
  if (!profile.statistics.coefficients) return;
  renderFit(profile);
}

// ------------------------------------------------------------------ profiles

async function refreshProfiles() {
  const [profiles, active] = await Promise.all([api("/calibrations"), api("/calibrations/active")]);
  $("active-profiles").replaceChildren(...Object.entries(active).map(([k, p]) => el("span", `${k}: ${p.id}`, { class: "chip ok", "data-kind": k })));
  const table = $("profiles");
  table.replaceChildren(el("tr"));
  for (const h of ["id", "kind", "created", "RMSE", "R²", "note", ""]) table.rows[0].append(el("th", h));
  for (const p of profiles) {
    const tr = el("tr", undefined, { "data-id": p.id, class: p.active ? "active" : "" });
    for (const v of [p.id, p.kind, p.created_at.slice(0, 19).replace("T", " "), fmt(p.summary.rmse), fmt(p.summary.r_squared, 6), p.note]) tr.append(el("td", v));
    const cell = tr.insertCell();
    if (p.active) cell.textContent = "active";
    else {
      const button = el("button", "activate", { type: "button", class: "activate" });
      button.addEventListener("click", async () => {
        try { await api(`/calibrations/${p.id}/activate`, { method: "POST" }); await refreshProfiles(); } catch (err) { $("save-result").textContent = err.message; }
      });
      cell.append(button);
    }
    tr.cells[0].addEventListener("click", () => showProfile(p.id));
    table.append(tr);
  }
}

// ------------------------------------------------------------------ the muscle sweep

function renderSweep(s) {
  $("sweep-live").hidden = false;
  $("sweep-progress").value = s.progress;
  const live = s.live_pressure_psig === null ? "–" : fmt(s.live_pressure_psig, 3);
  const paused = s.paused && s.status !== "paused" ? " (paused)" : "";
  let text = `${s.status}${paused} · step ${s.step + 1} of ${s.steps} · set-point ${fmt(s.setpoint_psig, 3)} psig · live ${live} psig`;
  if (s.message) text += ` · ${s.message}`;
  if (s.profile_id) text += ` · stored as ${s.profile_id}`;
  $("sweep-status").textContent = text;
  const waiting = s.status === "waiting_for_readings";
  $("operator-box").hidden = !waiting;
  if (waiting && $("operator-inputs").dataset.step !== String(s.step)) {
    $("operator-inputs").dataset.step = String(s.step);
    $("operator-inputs").replaceChildren(...Array.from({ length: s.readings_mm[s.step].length || Number($("sweep-readings").value) }, () => el("input", undefined, { type: "number", step: "0.5", class: "reading" })));
  }
  const table = $("sweep-table");
  table.replaceChildren(el("tr"));
  for (const h of ["step", "psig", "diameters (mm)"]) table.rows[0].append(el("th", h));
  s.setpoints_psig.forEach((p, i) => {
    const tr = el("tr", undefined, { class: i === s.step ? "current" : "" });
    for (const v of [i, p, s.readings_mm[i].map((d) => d.toFixed(1)).join(", ")]) tr.append(el("td", String(v)));
    table.append(tr);
  });
  if (s.status === "finished") { refreshProfiles(); if (s.profile_id) showProfile(s.profile_id); }
}

async function startSweep() {
  const plan = {
    rig: $("sweep-rig").value,
    source: $("sweep-source").value,
    start_psig: Number($("sweep-start").value),
    stop_psig: Number($("sweep-stop").value),
    step_psig: Number($("sweep-step-size").value),
    readings: Number($("sweep-readings").value),
  };
  if ($("sweep-settle").value !== "") plan.settle_s = Number($("sweep-settle").value);
  $("operator-inputs").dataset.step = "";
  sweepId = (await startRun("/calibrations/muscle/sweeps", plan, renderSweep, $("sweep-error"))) ?? sweepId;
}

function sweepCommand(action, payload) {
  return command(`/calibrations/muscle/sweeps/${sweepId}/${action}`, renderSweep, $("sweep-error"), payload);
}

// ------------------------------------------------------------------ wiring

async function init() {
  $("token").value = token();
  $("token").addEventListener("change", (e) => sessionStorage.setItem("grasper-token", e.target.value));
  $("kind").addEventListener("change", () => {
    upload = null; buildTable(); $("fit-step").hidden = true;
  });
  $("add-row").addEventListener("click", () => { addRow({}); countRows(); });
  $("clear-rows").addEventListener("click", () => { upload = null; buildTable(); });
  $("data-table").addEventListener("input", () => { upload = null; countRows(); });
  $("file").addEventListener("change", async (e) => {
    const file = e.target.files[0];
    if (!file) return;
    const text = await file.text();
    upload = { text, type: file.name.toLowerCase().endsWith(".json") ? "application/json" : "text/csv" };
    const draft = await fit();
    if (draft) buildTable(draft.data); // what was read, in canonical units, editable
  });
  $("fit").addEventListener("click", fit);
  $("save").addEventListener("click", () => save(false));
  $("save-activate").addEventListener("click", () => save(true));
  $("sweep-start-button").addEventListener("click", startSweep);
  $("sweep-pause").addEventListener("click", () => sweepCommand("pause"));
  $("sweep-resume").addEventListener("click", () => sweepCommand("resume"));
  $("sweep-abort").addEventListener("click", () => sweepCommand("abort"));
  $("sweep-redo").addEventListener("click", () => sweepCommand("redo", { step: Number($("sweep-redo-step").value) }));
  $("sweep-submit").addEventListener("click", () => sweepCommand("readings", { diameters_mm: [...document.querySelectorAll("#operator-inputs input")].map((i) => Number(i.value)) }));
  buildTable();
  const rigs = await api("/rig");
  for (const select of [$("sweep-rig"), $("jaw-run-rig")]) {
    select.replaceChildren(...rigs.rigs.map((r) => el("option", r.kind, { value: r.kind })));
  }
  initJawRun(async (profileId) => { await refreshProfiles(); await showProfile(profileId); });
  await refreshProfiles();
}

init();
