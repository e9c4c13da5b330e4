// The experiments page: start and follow stored sweeps (grasp mode, force sensing,
// controller version, harm settings), and for one experiment the bed map coloured by
// outcome, crush, dent or grasp attempts, success against mass / size / friction / height in
// bins, the failures by cause, and a failed episode replayed as a trial with one click.

import { api, headers, setToken, token } from "/static/api.js";

const OUTCOME_COLOURS = { success: "#2e7d32", failure: "#c62828", error: "#757575" };
const BED_HALF_M = 0.255;
const BINS = 8;
const EPISODE_PAGE = 5000;
const $ = (id) => document.getElementById(id);
const state = { selected: null, experiment: null, episodes: [], ws: null, colourBy: "outcome" };

// The colour of an episode on the bed map by the chosen property, and that property's legend.
const COLOURINGS = {
  outcome: { legend: "green placed, red failed, grey error", colour: (e) => OUTCOME_COLOURS[e.outcome] || "#000" },
  crushed: { legend: "red crushed, green intact, grey not fragile", colour: (e) => (e.crush_force_n === null ? "#9e9e9e" : e.crushed ? "#c62828" : "#2e7d32") },
  deformation: {
    legend: "dent: green none, to red at the experiment's deepest",
    colour: (e, max) => `hsl(${120 - 120 * Math.min(1, (e.deformation_mm || 0) / (max || 1))}, 70%, 38%)`,
  },
  grasp_attempts: {
    legend: "grasps: green 1, orange 2, red 3 or more",
    colour: (e) => ["#2e7d32", "#2e7d32", "#ef6c00", "#c62828"][Math.min(3, e.grasp_attempts || 1)],
  },
};

function canvas2d(canvas) {
  const ratio = window.devicePixelRatio || 1;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  canvas.width = w * ratio; canvas.height = h * ratio;
  const ctx = canvas.getContext("2d");
  ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
  ctx.clearRect(0, 0, w, h);
  ctx.font = "12px system-ui, sans-serif";
  return { ctx, w, h };
}

function drawBedMap(episodes) {
  const canvas = $("bed-map");
  const { ctx, w, h } = canvas2d(canvas);
  const side = Math.min(w, h - 14) - 30, x0 = (w - side) / 2, y0 = 34;
  const px = (x) => x0 + ((x + BED_HALF_M) / (2 * BED_HALF_M)) * side;
  const py = (y) => y0 + ((BED_HALF_M - y) / (2 * BED_HALF_M)) * side;
  const colouring = COLOURINGS[state.colourBy];
  const deepest = Math.max(0, ...episodes.map((e) => e.deformation_mm || 0));
  ctx.strokeStyle = "#90a4ae"; ctx.strokeRect(x0, y0, side, side);
  ctx.fillStyle = "#1d1d1f"; ctx.fillText("bed (510 x 510 mm): object start -> target", x0, 14);
  ctx.fillText(colouring.legend, x0, 28);
  for (const e of episodes) {
    const colour = colouring.colour(e, deepest);
    ctx.strokeStyle = colour; ctx.globalAlpha = 0.35;
    ctx.beginPath(); ctx.moveTo(px(e.obj_x), py(e.obj_y)); ctx.lineTo(px(e.target_x), py(e.target_y)); ctx.stroke();
    ctx.globalAlpha = 1; ctx.fillStyle = colour;
    ctx.beginPath(); ctx.arc(px(e.obj_x), py(e.obj_y), 4, 0, 2 * Math.PI); ctx.fill();
    ctx.fillRect(px(e.target_x) - 1.5, py(e.target_y) - 1.5, 3, 3);
  }
  canvas.dataset.points = String(episodes.length);
  canvas.dataset.colourBy = state.colourBy;
}

// Success rate per bin of `value(e)`; bar labels give the episodes in each bin.
function drawBins(canvasId, title, episodes, value) {
  const canvas = $(canvasId);
  const { ctx, w, h } = canvas2d(canvas);
  ctx.fillStyle = "#1d1d1f"; ctx.fillText(`success vs ${title}`, 8, 14);
  const values = episodes.map(value);
  if (!values.length) { canvas.dataset.bins = "0"; return; }
  const lo = Math.min(...values), hi = Math.max(...values), span = hi - lo || 1;
  const bins = Array.from({ length: BINS }, () => ({ n: 0, ok: 0 }));
  values.forEach((v, i) => {
    const b = bins[Math.min(BINS - 1, Math.floor(((v - lo) / span) * BINS))];
    b.n += 1; b.ok += episodes[i].outcome === "success" ? 1 : 0;
  });
  const left = 30, bottom = h - 22, top = 24, bw = (w - left - 10) / BINS;
  ctx.strokeStyle = "#90a4ae"; ctx.beginPath(); ctx.moveTo(left, top); ctx.lineTo(left, bottom); ctx.lineTo(w - 10, bottom); ctx.stroke();
  ctx.fillText("1", 18, top + 4); ctx.fillText("0", 18, bottom);
  bins.forEach((b, i) => {
    const x = left + i * bw + 2;
    if (b.n) {
      const rate = b.ok / b.n;
      ctx.fillStyle = "#43a047"; ctx.fillRect(x, bottom - rate * (bottom - top), bw - 4, rate * (bottom - top));
      ctx.fillStyle = "#1d1d1f"; ctx.fillText(String(b.n), x + 2, bottom - 4 - rate * (bottom - top));
    }
  });
  ctx.fillStyle = "#1d1d1f";
  ctx.fillText(lo.toPrecision(3), left, h - 6);
  ctx.fillText(hi.toPrecision(3), w - 50, h - 6);
  canvas.dataset.bins = String(bins.filter((b) => b.n).length);
}

function drawAll() {
  const eps = state.episodes;
  drawBedMap(eps);
  drawBins("bin-mass", "mass (kg)", eps, (e) => e.mass_kg);
  drawBins("bin-size", "width (m)", eps, (e) => Math.max(e.size_x, e.size_y));
  drawBins("bin-friction", "friction", eps, (e) => e.friction);
  drawBins("bin-height", "object height (m)", eps, (e) => e.size_z);
}

function showExperiment(exp) {
  state.experiment = exp;
  const total = exp.config.episodes;
  $("experiment-title").textContent = `Experiment ${exp.id}: ${total} episodes, seed ${exp.config.seed}`;
  $("experiment-status").textContent = exp.status;
  $("experiment-status").className = `status-${exp.status}`;
  $("experiment-settings").textContent = settingsText(exp.config);
  $("experiment-reason").textContent = exp.reason || "";
  const rate = exp.success_rate === null ? "-" : `${(100 * exp.success_rate).toFixed(0)} %`;
  $("progress").max = total; $("progress").value = exp.episodes_done;
  const crushed = exp.crushed ? `, crushed ${exp.crushed}` : "";
  $("progress-text").textContent = `${exp.episodes_done} / ${total}, success ${rate}${crushed}, retried ${exp.retried}`;
  $("abort").hidden = exp.status !== "running";
  $("resume").hidden = exp.status === "running" || exp.episodes_done >= total;
  $("csv-link").hidden = false;
  $("csv-link").href = `/experiments/${exp.id}/episodes.csv`;
  const failures = $("failures").querySelector("tbody");
  failures.replaceChildren(...Object.entries(exp.failures).map(([cause, n]) => row([n, cause])));
}

function settingsText(config) {
  const mode = config.grasp_mode;
  const params = Object.entries(mode).filter(([k]) => k !== "name").map(([k, v]) => ` ${k} ${v}`).join("");
  const parts = [`mode ${mode.name}${params}`, `${config.force_sensing} sensing`,
    `controller ${config.controller.name} (${(config.controller.sha256 || "?").slice(0, 12)})`];
  if (config.crush_force_n) parts.push(`crush force ${config.crush_force_n[0]}-${config.crush_force_n[1]} N`);
  if (config.yield_force_n !== null) parts.push(`yield force ${config.yield_force_n} N`);
  return parts.join(", ");
}

function row(cells) {
  const tr = document.createElement("tr");
  for (const c of cells) { const td = document.createElement("td"); td.textContent = String(c); tr.append(td); }
  return tr;
}

async function loadEpisodes(id) {
  const all = [];
  for (let offset = 0; ; offset += EPISODE_PAGE) {
    const page = await api(`/experiments/${id}/episodes?limit=${EPISODE_PAGE}&offset=${offset}`);
    all.push(...page.items);
    if (all.length >= page.total || !page.items.length) break;
  }
  if (state.selected !== id) return;
  state.episodes = all;
  const failed = all.filter((e) => e.outcome !== "success");
  $("failed-episodes").querySelector("tbody").replaceChildren(...failed.map((e) => {
    const harm = e.crushed ? "crushed" : e.deformation_mm ? `dent ${e.deformation_mm.toFixed(2)} mm` : "";
    const tr = row([e.idx, e.seed, `${e.shape} ${e.mass_kg.toFixed(3)} kg`, e.grasp_attempts ?? "-", harm, e.failure_cause || e.outcome]);
    tr.dataset.idx = String(e.idx);
    tr.addEventListener("click", () => replay(e));
    return tr;
  }));
  drawAll();
}

async function replay(episode) {
  const task = episode.task;
  const config = state.experiment.config;
  const body = {
    rig: "sim",
    object: task.object,
    object_position: task.object_position,
    target_position: task.target_position,
    seed: task.seed,
    realtime: true,
    controller: config.controller.name,
    grasp_mode: config.grasp_mode.name,
    options: {
      start_position: task.start_position,
      pneumatics: task.pneumatics,
      max_duration_s: config.max_time_s,
      force_sensing: config.force_sensing,
      ...Object.fromEntries(Object.entries(config.grasp_mode).filter(([k]) => k !== "name")),
    },
  };
  try {
    await api("/trials", { method: "POST", headers: headers(true), body: JSON.stringify(body) });
    window.location.href = "/";
  } catch (err) { $("replay-error").textContent = `replay failed: ${err.message}`; }
}

function follow(id) {
  if (state.ws) state.ws.close();
  const proto = location.protocol === "https:" ? "wss" : "ws";
  const ws = new WebSocket(`${proto}://${location.host}/experiments/${id}/progress`, token() ? ["bearer", token()] : []);
  state.ws = ws;
  let lastDone = -1;
  ws.onmessage = (msg) => {
    const data = JSON.parse(msg.data);
    if (state.selected !== id) return;
    showExperiment(data.experiment);
    if (data.type === "progress" && data.eta_s !== null) {
      $("progress-text").textContent += `, ${data.rate_per_s.toFixed(2)} ep/s, ${data.eta_s.toFixed(0)} s left`;
    }
    if (data.experiment.episodes_done !== lastDone || data.type === "end") {
      lastDone = data.experiment.episodes_done;
      loadEpisodes(id);
    }
    if (data.type === "end") refreshList();
  };
}

async function select(id) {
  state.selected = id;
  state.episodes = [];
  document.querySelectorAll("#experiment-rows tr").forEach((tr) => tr.classList.toggle("selected", tr.dataset.id === String(id)));
  const exp = await api(`/experiments/${id}`);
  showExperiment(exp);
  await loadEpisodes(id);
  if (exp.status === "running") follow(id);
}

async function refreshList() {
  const mode = $("mode-filter").value;
  const page = await api(`/experiments?limit=50${mode ? `&grasp_mode=${encodeURIComponent(mode)}` : ""}`);
  $("experiment-rows").replaceChildren(...page.items.map((e) => {
    const rate = e.success_rate === null ? "-" : `${(100 * e.success_rate).toFixed(0)} %`;
    const crushed = e.crushed_rate === null ? "-" : `${(100 * e.crushed_rate).toFixed(0)} %`;
    const tr = row([e.id, e.status, `${e.episodes_done}/${e.config.episodes}`, rate, crushed, e.config.grasp_mode.name, e.config.seed]);
    tr.dataset.id = String(e.id);
    tr.classList.toggle("selected", e.id === state.selected);
    tr.addEventListener("click", () => select(e.id));
    return tr;
  }));
}

async function start(event) {
  event.preventDefault();
  const f = new FormData(event.target);
  const body = {
    episodes: Number(f.get("episodes")),
    seed: Number(f.get("seed")),
    engine: f.get("engine"),
    workers: Number(f.get("workers")),
    max_time_s: Number(f.get("max_time_s")),
    grasp_mode: { name: f.get("grasp_mode") },
    force_sensing: f.get("force_sensing"),
    controller: f.get("controller"),
  };
  for (const name of state.modeParameters) {  // the page's fields; the others keep their defaults
    const value = f.get(name);
    if (value !== null && value !== "") body.grasp_mode[name] = Number(value);
  }
  if (f.get("crush_lo") !== "" || f.get("crush_hi") !== "") body.crush_force_n = [Number(f.get("crush_lo")), Number(f.get("crush_hi"))];
  if (f.get("yield_force_n") !== "") body.yield_force_n = Number(f.get("yield_force_n"));
  $("form-error").textContent = "";
  try {
    const exp = await api("/experiments", { method: "POST", headers: headers(true), body: JSON.stringify(body) });
    await refreshList();
    await select(exp.id);
  } catch (err) { $("form-error").textContent = err.message; }
}

async function post(action) {
  if (!state.experiment) return;
  try {
    const exp = await api(`/experiments/${state.experiment.id}/${action}`, { method: "POST", headers: headers(false) });
    showExperiment(exp);
    if (exp.status === "running") follow(exp.id);
  } catch (err) { $("experiment-reason").textContent = err.message; }
  refreshList();
}

async function init() {
  const health = await api("/health");
  if (health.auth_required) {
    $("token-box").hidden = false;
    $("token").value = token();
    $("token").addEventListener("change", (e) => setToken(e.target.value));
  }
  const options = await api("/experiments/options");
  state.modeParameters = options.mode_parameters;
  const fill = (select, names, blank) => select.replaceChildren(...(blank ? [""] : []).concat(names).map((n) => {
    const option = document.createElement("option"); option.value = n; option.textContent = n || "every mode"; return option;
  }));
  fill($("grasp-mode"), options.grasp_modes);
  fill($("mode-filter"), options.grasp_modes, true);
  fill($("force-sensing"), options.force_sensing);
  fill($("controller"), options.controllers);
  fill($("engine"), options.engines);
  $("mode-filter").addEventListener("change", refreshList);
  $("colour-by").addEventListener("change", (e) => { state.colourBy = e.target.value; drawBedMap(state.episodes); });
  $("experiment-form").addEventListener("submit", start);
  $("abort").addEventListener("click", () => post("abort"));
  $("resume").addEventListener("click", () => post("resume"));
  await refreshList();
  drawAll();
  setInterval(refreshList, 3000);
}

init().catch((err) => { $("form-error").textContent = `page failed to start: ${err.message}`; });
