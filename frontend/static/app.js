// The dashboard: trials list, start / abort / e-stop, live plots over the trial stream,
// CSV export and the overlay of a second run for comparison.
import { LinePlot, romanPhase } from "/static/plot.js";

const COMMAND_NEURONS = [
  "move_to_object", "reach_object", "close_grasper", "lift_object",
  "move_to_target", "reach_target", "release_object", "retract_grasper",
];
const COLOURS = ["#1565c0", "#c62828", "#2e7d32", "#6a1b9a", "#ef6c00", "#00838f", "#ad1457", "#4e342e"];
const PAGE = 15;

const state = { offset: 0, total: 0, primary: null, compare: null, authRequired: false, health: null };
const $ = (id) => document.getElementById(id);

const plots = {
  command: new LinePlot($("plot-command"), { title: "command neurons" }),
  kinematics: new LinePlot($("plot-kinematics"), { title: "grasper position and command", unit: "m" }),
  pressures: new LinePlot($("plot-pressures"), { title: "pressures", unit: "psig" }),
  forces: new LinePlot($("plot-forces"), { title: "jaw forces", unit: "N" }),
};

function token() { return sessionStorage.getItem("grasper-token") || ""; }

function headers(json) {
  const h = json ? { "Content-Type": "application/json" } : {};
  if (token()) h.Authorization = `Bearer ${token()}`;
  return h;
}

async function api(path, options = {}) {
  const response = await fetch(path, options);
  const body = response.headers.get("content-type")?.includes("json") ? await response.json() : null;
  if (!response.ok) {
    const err = new Error(body?.message || `${response.status} ${response.statusText}`);
    err.status = response.status;
    err.body = body;
    throw err;
  }
  return body;
}

// A trial's steps, column by column, filled from its stream (live or replay).
class TrialData {
  constructor(id, onChange) {
    this.id = id;
    this.onChange = onChange;
    this.trial = null;
    this.names = [];
    this.commandIdx = [];
    this.cols = {};
    this.steps = 0;
    this.phases = [];
  }

  open() {
    const proto = location.protocol === "https:" ? "wss" : "ws";
    const protocols = token() ? ["bearer", token()] : [];
    this.ws = new WebSocket(`${proto}://${location.host}/trials/${this.id}/stream`, protocols);
    this.ws.onmessage = (event) => this.receive(JSON.parse(event.data));
    this.ws.onclose = (event) => {
      if (event.code !== 1000 && event.code !== 1005) {
        showError(`stream of trial ${this.id} closed: ${event.reason || event.code}`);
      }
    };
  }

  close() { if (this.ws) this.ws.close(1000); }

  receive(msg) {
    if (msg.type === "trial") {
      this.trial = msg.trial;
      this.names = msg.neuron_names;
      const commands = msg.command_neurons && msg.command_neurons.length ? msg.command_neurons : COMMAND_NEURONS;
      this.commandIdx = commands.map((n) => [n, this.names.indexOf(n)]).filter(([, i]) => i >= 0);
    } else if (msg.type === "steps") {
      for (const step of msg.steps) this.add(step);
    } else if (msg.type === "step") {
      this.add(msg.step);
    } else if (msg.type === "end") {
      this.trial = msg.trial;
      refreshTrials();
      refreshRigs();
    }
    this.onChange(this);
  }

  add(step) {
    for (const [key, value] of Object.entries(step)) {
      if (key === "activities") continue;
      (this.cols[key] ||= []).push(value);
    }
    for (const [name, i] of this.commandIdx) (this.cols[`a:${name}`] ||= []).push(step.activities[i]);
    const last = this.phases[this.phases.length - 1];
    if (last && last.phase === step.phase) last.end = step.t;
    else {
      if (last) last.end = step.t;
      this.phases.push({ phase: step.phase, start: step.t, end: step.t });
    }
    this.steps += 1;
  }

  col(key) { return this.cols[key] || []; }
}

function traces(data, keys, dash) {
  return keys.map(([key, label], i) => ({
    label, colour: COLOURS[i % COLOURS.length], dash, xs: data.col("t"), ys: data.col(key),
  }));
}

function redraw() {
  const runs = [state.primary, state.compare].filter(Boolean);
  const phases = state.primary ? state.primary.phases : [];
  const collect = (fn) => runs.flatMap((data, i) => fn(data, i === 1));
  plots.command.set(collect((d, dash) => traces(d, d.commandIdx.map(([n]) => [`a:${n}`, n.replaceAll("_", " ")]), dash)), phases);
  plots.kinematics.set(collect((d, dash) => traces(d, [
    ["x_g", "x"], ["y_g", "y"], ["z_g", "z"], ["x_c", "x cmd"], ["y_c", "y cmd"], ["z_c", "z cmd"],
  ], dash)), phases);
  plots.pressures.set(collect((d, dash) => traces(d, [
    ["p_muscle", "muscle"], ["p_jaw1", "jaw 1"], ["p_jaw2", "jaw 2"], ["p_jaw3", "jaw 3"],
  ], dash)), phases);
  plots.forces.set(collect((d, dash) => traces(d, [["f1", "F1"], ["f2", "F2"], ["f3", "F3"]], dash)), phases);
  renderHead();
}

function renderHead() {
  const data = state.primary;
  if (!data || !data.trial) return;
  const t = data.trial;
  $("trial-title").textContent = `Trial ${t.id} · ${t.rig} · ${objectName(t)}`;
  $("trial-status").textContent = `${t.status} · ${data.steps} steps`;
  $("trial-status").className = `status-${t.status}`;
  $("trial-reason").textContent = t.reason ? `reason: ${t.reason}` : "";
  $("abort").hidden = !["queued", "running"].includes(t.status);
  const csv = $("csv-link");
  csv.hidden = false;
  csv.href = `/trials/${t.id}/steps.csv`;
  $("compare-note").textContent = state.compare ? `dashed: trial ${state.compare.id} (overlay)` : "";
  const rows = (t.summary?.phases || data.phases.map((p) => ({ phase: p.phase, start_t: p.start, duration_s: p.end - p.start })));
  $("phase-table").innerHTML = rows.length
    ? "<tr><th>phase</th><th>start (s)</th><th>duration (s)</th></tr>" + rows.map((p) =>
      `<tr><td>${romanPhase(p.phase)}</td><td>${p.start_t.toFixed(1)}</td><td>${p.duration_s.toFixed(1)}</td></tr>`).join("")
    : "";
}

function objectName(trial) {
  const obj = trial.config?.request?.object;
  return typeof obj === "string" ? obj : obj ? `${obj.shape} ${obj.mass_kg} kg` : "";
}

function select(id) {
  if (state.primary) state.primary.close();
  state.primary = new TrialData(id, redraw);
  state.primary.open();
  refreshTrials();
}

function toggleCompare(id) {
  if (state.compare) state.compare.close();
  if (state.compare && state.compare.id === id) { state.compare = null; redraw(); refreshTrials(); return; }
  state.compare = new TrialData(id, redraw);
  state.compare.open();
  refreshTrials();
}

async function refreshTrials() {
  const status = $("status-filter").value;
  const query = new URLSearchParams({ limit: PAGE, offset: state.offset });
  if (status) query.set("status", status);
  try {
    const page = await api(`/trials?${query}`);
    state.total = page.total;
    $("page-info").textContent = page.total ? `${page.offset + 1}-${page.offset + page.items.length} of ${page.total}` : "none";
    $("trial-rows").innerHTML = "";
    for (const t of page.items) {
      const tr = document.createElement("tr");
      tr.dataset.id = t.id;
      if (state.primary && state.primary.id === t.id) tr.className = "selected";
      const success = t.summary ? (t.summary.success ? "✓" : "✗") : "";
      const compareChecked = state.compare && state.compare.id === t.id ? "checked" : "";
      tr.innerHTML = `<td>${t.id}</td><td>${t.rig}</td><td>${objectName(t)}</td>` +
        `<td class="status-${t.status}">${t.status}</td><td>${success}</td>` +
        `<td><input type="checkbox" class="cmp" title="overlay in the plots" ${compareChecked}></td>` +
        `<td><a href="/trials/${t.id}/steps.csv" class="csv">csv</a></td>`;
      tr.addEventListener("click", (event) => {
        if (event.target.classList.contains("cmp")) toggleCompare(t.id);
        else if (!event.target.classList.contains("csv")) select(t.id);
      });
      $("trial-rows").appendChild(tr);
    }
  } catch (err) {
    showError(`trials: ${err.message}`);
  }
}

async function refreshRigs() {
  try {
    const info = await api("/rig");
    $("rig-status").innerHTML = info.rigs.map((r) => {
      const cls = !r.connected && r.kind !== "sim" ? "down" : r.running_trial_id ? "busy" : "ok";
      const what = r.running_trial_id ? `trial ${r.running_trial_id}` : r.connected || r.kind === "sim" ? "idle" : "not connected";
      return `<span class="chip ${cls}" data-rig="${r.kind}">${r.kind}: ${what}</span>`;
    }).join("");
    const rigSelect = $("rig-select");
    if (!rigSelect.options.length) {
      for (const r of info.rigs) rigSelect.add(new Option(r.kind, r.kind));
      for (const name of Object.keys(info.presets)) $("object-select").add(new Option(name, name));
    }
    if (info.viewer_url) {
      $("viewer-line").hidden = false;
      $("viewer-link").href = info.viewer_url;
    }
  } catch (err) {
    showError(`rig: ${err.message}`);
  }
}

function showError(message) { $("form-error").textContent = message; }

async function startTrial(event) {
  event.preventDefault();
  const f = new FormData(event.target);
  const num = (k) => Number(f.get(k));
  const body = {
    rig: f.get("rig"),
    object: f.get("object"),
    object_position: [num("ox"), num("oy"), num("oz")],
    target_position: [num("tx"), num("ty"), num("tz")],
    seed: num("seed"),
    realtime: f.get("realtime") === "on",
    queue: f.get("queue") === "on",
  };
  showError("");
  try {
    const trial = await api("/trials", { method: "POST", headers: headers(true), body: JSON.stringify(body) });
    state.offset = 0;
    select(trial.id);
  } catch (err) {
    const fields = err.body?.detail;
    showError(Array.isArray(fields) ? fields.map((d) => `${d.field}: ${d.reason}`).join("\n") : err.message);
  }
}

async function abortSelected() {
  if (!state.primary) return;
  try {
    await api(`/trials/${state.primary.id}/abort`, { method: "POST", headers: headers(false) });
  } catch (err) { showError(`abort: ${err.message}`); }
  refreshTrials();
}

async function estop() {
  try {
    const out = await api("/rig/estop", { method: "POST", headers: headers(false) });
    showError(`e-stop: ${out.detail}`);
  } catch (err) { showError(`e-stop failed: ${err.message}`); }
  refreshTrials();
  refreshRigs();
}

async function init() {
  state.health = await api("/health");
  if (state.health.auth_required) {
    $("token-box").hidden = false;
    $("token").value = token();
    $("token").addEventListener("change", (e) => sessionStorage.setItem("grasper-token", e.target.value));
  }
  $("start-form").addEventListener("submit", startTrial);
  $("abort").addEventListener("click", abortSelected);
  $("estop").addEventListener("click", estop);
  $("status-filter").addEventListener("change", () => { state.offset = 0; refreshTrials(); });
  $("prev-page").addEventListener("click", () => { state.offset = Math.max(0, state.offset - PAGE); refreshTrials(); });
  $("next-page").addEventListener("click", () => {
    if (state.offset + PAGE < state.total) { state.offset += PAGE; refreshTrials(); }
  });
  await refreshRigs();
  await refreshTrials();
  setInterval(refreshTrials, 2000);
  setInterval(refreshRigs, 2000);
  redraw();
}

init().catch((err) => showError(`dashboard failed to start: ${err.message}`));
