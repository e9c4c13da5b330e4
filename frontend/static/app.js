// The dashboard: trials list, start / abort / e-stop, one trial or a comparison per address
// (/?trial=ID, /?compare=ID,ID&align=N, either with &neurons=a,b: the explorer's selection),
// live and replayed plots, tables and the note.
import { api, describe, send, setToken, token } from "/static/api.js";
import { Chart } from "/static/charts.js";
import { StartForm } from "/static/form.js";
import { NetworkView, stepAt } from "/static/network.js";
import { PANELS } from "/static/panels.js";
import { readIdleRigs, renderRigPanel } from "/static/rig_panel.js";
import { TrialData } from "/static/trial_data.js";
import { objectName, phaseTable, settingsTable, summaryTable } from "/static/trial_view.js";
import { TrialsList } from "/static/trials_list.js";
import { ViewerLink } from "/static/viewer_link.js";

const $ = (id) => document.getElementById(id);
const state = {
  open: new Map(), ids: [], align: 0, selected: [], phaseNames: [], pending: null, cursorT: null, network: null,
};

function notify(message, error = false) {
  $("notice").textContent = message;
  $("notice").className = error ? "error" : "";
}

const view = {
  syncKey: "grasper-trial-view",
  get selected() { return state.selected; },
  // The shown trials with their time offsets (0, or their onset of the aligned phase).
  runs() {
    return state.ids.map((id) => state.open.get(id)).filter((d) => d && d.trial)
      .map((data) => ({ data, offset: state.align ? data.onset(state.align) ?? 0 : 0 }));
  },
  // Every shown trial's phases (run k of a comparison is band row k).
  bands() {
    return this.runs().map((r) => ({
      id: r.data.id,
      spans: r.data.phaseSpans().map((p) => ({ phase: p.phase, start: p.start_t - r.offset, end: p.end_t - r.offset })),
    }));
  },
  onCursor(t) {
    $("view").dataset.cursor = t;
    state.cursorT = t;
    showNetwork();
    const first = this.runs()[0];
    if (first) viewer.cursor(t + first.offset);
  },
  caption() { return this.runs().map((r) => `trial ${r.data.id} (${objectName(r.data.trial)})`).join(" vs "); },
  fileStem() { return `trial-${state.ids.join("-")}`; },
};

const charts = PANELS.map((panel) => {
  const el = document.createElement("figure");
  el.className = "panel";
  el.id = `plot-${panel.id}`;
  el.innerHTML = `<figcaption>${panel.title}<button type="button" class="png" title="download this plot as PNG">PNG</button></figcaption><div class="chart"></div>`;
  $("plots").appendChild(el);
  return new Chart(panel, el, view);
});

const viewerPanel = document.createElement("figure");
viewerPanel.className = "panel";
viewerPanel.id = "viewer-panel";
viewerPanel.hidden = true;
viewerPanel.innerHTML = `<figcaption>3D view (viser)<a target="_blank" rel="noopener">open on its own</a></figcaption>` +
  `<button type="button" class="load">show the 3D view here</button><iframe title="3D view of the rig" hidden></iframe>`;
$("plots").appendChild(viewerPanel);
const viewer = new ViewerLink(viewerPanel, (id, t) => {
  const first = view.runs()[0];
  if (!first || first.data.id !== id) return;
  for (const chart of charts) if (!chart.element.hidden) chart.showTime(t - first.offset);
  view.onCursor(t - first.offset);
});

// Redraws are coalesced to one per animation frame, however many steps arrived.
function schedule(rebuild) {
  if (state.pending) { state.pending.rebuild ||= rebuild; return; }
  state.pending = { rebuild };
  requestAnimationFrame(() => {
    const { rebuild: all } = state.pending;
    state.pending = null;
    render(all);
  });
}

function render(rebuild) {
  const runs = view.runs();
  for (const chart of charts) {
    const hidden = !runs.length || (chart.panel.id === "neurons" && !state.selected.length);
    chart.element.hidden = hidden;
    if (hidden) continue;
    if (rebuild || !chart.plot) chart.build();
    else chart.update();
  }
  renderHead(runs, rebuild);
  showNetwork();
  viewerPanel.hidden = !runs.length || !viewer.url;
  const only = runs.length === 1 ? runs[0].data : null;
  viewer.follow(only && only.ended ? only.id : null);
}

// The diagram at the cursor's time, or at the latest step while no cursor was placed.
function showNetwork() {
  const first = view.runs()[0];
  if (!state.network || !first) return;
  const ts = first.data.col("t");
  const index = state.cursorT == null ? ts.length - 1 : stepAt(ts, state.cursorT + first.offset);
  state.network.show(first.data, index);
  $("network-time").textContent = index >= 0 ? `at t = ${ts[index].toFixed(1)} s of trial ${first.data.id}` : "";
}

// The header and tables; the summary and settings change only when a trial starts or ends.
function renderHead(runs, rebuild) {
  const first = runs[0];
  $("links").hidden = !first;
  $("align-box").hidden = runs.length < 2;
  $("note-form").hidden = runs.length !== 1;
  if (!first) return;
  const t = first.data.trial;
  const ids = runs.map((r) => r.data.id);
  $("trial-title").textContent = runs.length > 1
    ? `Comparing trials ${ids.join(", ")}`
    : `Trial ${t.id} · ${t.rig} · ${objectName(t)}`;
  $("trial-status").textContent = runs.length > 1 ? "" : `${t.status} · ${first.data.steps} steps`;
  $("trial-status").className = `status-${t.status}`;
  $("trial-reason").textContent = runs.length === 1 && t.reason ? `reason: ${t.reason}` : "";
  $("abort").hidden = runs.length > 1 || !["queued", "running"].includes(t.status);
  $("csv-link").href = `/trials/${t.id}/steps.csv`;
  const compare = ids.length > 1 ? `?compare=${ids.slice(1).join(",")}` : "";
  $("svg-link").href = `/trials/${t.id}/figure.svg${compare}`;
  $("pdf-link").href = `/trials/${t.id}/figure.pdf${compare}`;
  $("phase-table").innerHTML = phaseTable(runs, state.phaseNames);
  if (rebuild) {
    $("summary-table").innerHTML = summaryTable(runs);
    $("settings-table").innerHTML = settingsTable(runs);
  }
}

function dataFor(id) {
  if (!state.open.has(id)) {
    const data = new TrialData(id, (d, type) => {
      schedule(type === "trial" || type === "end");
      if (type === "end") { list.refresh(); refreshRigs(); }
    }, (msg) => notify(msg, true));
    state.open.set(id, data);
    data.open();
  }
  return state.open.get(id);
}

// Show trials `ids` (one: the trial view; several: a comparison); `push` records the address.
function show(ids, push = true) {
  state.ids = ids;
  state.cursorT = null;
  for (const [id, data] of state.open) if (!ids.includes(id)) { data.close(); state.open.delete(id); }
  ids.forEach(dataFor);
  if (push) history.pushState(null, "", address());
  if (ids.length === 1) loadNote(ids[0]);
  if (!ids.length) $("trial-title").textContent = "No trial selected: pick one in the list or start one";
  schedule(true);
  list.render();
}

// The address of what is shown: the trial or the comparison, and the selected neurons.
function address() {
  const ids = state.ids;
  const parts = ids.length > 1 ? [`compare=${ids.join(",")}`, ...(state.align ? [`align=${state.align}`] : [])]
    : ids.length ? [`trial=${ids[0]}`] : [];
  if (state.selected.length) parts.push(`neurons=${state.selected.map(encodeURIComponent).join(",")}`);
  return `/${parts.length ? `?${parts.join("&")}` : ""}`;
}

function fromAddress() {
  const q = new URLSearchParams(location.search);
  const ids = (q.get("compare") || q.get("trial") || "").split(",").map(Number).filter((n) => Number.isInteger(n) && n > 0);
  state.align = Number(q.get("align")) || 0;
  $("align").value = String(state.align);
  state.ids = [...new Set(ids)];
  state.network.select((q.get("neurons") || "").split(",").filter(Boolean));
  if (state.selected.length) $("explorer-box").open = true;
  show(state.ids, false);
}

function toggleCompare(id) {
  const ids = state.ids.includes(id) ? state.ids.filter((i) => i !== id) : [...state.ids, id];
  show(ids);
}

async function loadNote(id) {
  try {
    const out = await api(`/trials/${id}/note`);
    if (state.ids.length === 1 && state.ids[0] === id) { $("note").value = out.note; $("note-status").textContent = ""; }
  } catch (err) { notify(`note: ${err.message}`, true); }
}

async function saveNote(event) {
  event.preventDefault();
  const id = state.ids[0];
  try {
    const out = await send("PUT", `/trials/${id}/note`, { note: $("note").value });
    $("note-status").textContent = out.updated_at ? `saved ${out.updated_at.slice(11, 19)} UTC` : "note removed";
    list.refresh();
  } catch (err) { $("note-status").textContent = `not saved: ${describe(err)}`; }
}

const list = new TrialsList($("trials-table"), {
  open: (id) => show([id]),
  toggleCompare,
  selected: () => (state.ids.length === 1 ? state.ids[0] : null),
  comparing: () => (state.ids.length > 1 ? state.ids : []),
  error: (msg) => notify(msg, true),
});

const form = new StartForm($("start-form"), (trial) => { show([trial.id]); list.refresh(); });

async function refreshRigs() {
  try {
    const info = await api("/rig");
    $("rig-status").innerHTML = info.rigs.map((r) => {
      const cls = !r.connected && r.kind !== "sim" ? "down" : r.running_trial_id ? "busy" : "ok";
      const what = r.running_trial_id ? `trial ${r.running_trial_id}` : r.connected || r.kind === "sim" ? "idle" : "not connected";
      return `<span class="chip ${cls}" data-rig="${r.kind}">${r.kind}: ${what}</span>`;
    }).join("");
    form.fill(info.rigs, info.presets);
    if ($("rig-box").open) await renderRigPanel($("rig-panel"), info.rigs);
    if (info.viewer_url) viewer.setUrl(info.viewer_url);
  } catch (err) { notify(`rig: ${err.message}`, true); }
}

async function estop() {
  try {
    const out = await send("POST", "/rig/estop");
    notify(`e-stop: ${out.detail}`, Object.keys(out.failures).length > 0);
  } catch (err) { notify(`e-stop failed: ${err.message}`, true); }
  list.refresh();
  refreshRigs();
}

async function abortShown() {
  try { await send("POST", `/trials/${state.ids[0]}/abort`); } catch (err) { notify(`abort: ${err.message}`, true); }
  list.refresh();
}

async function init() {
  const [health, network, versions] = await Promise.all([api("/health"), api("/controller/network"), api("/controller/versions")]);
  form.fillControllers(versions);
  state.phaseNames = network.phases.map((p) => p.name);
  state.network = new NetworkView($("explorer"), $("diagram"), network, (names) => {
    state.selected = names;
    history.replaceState(null, "", address());
    schedule(true);
  });
  $("align").innerHTML = `<option value="0">time</option>` +
    network.phases.map((p) => `<option value="${p.number}">onset of phase ${p.roman} (${p.name})</option>`).join("");
  $("align").addEventListener("change", (e) => { state.align = Number(e.target.value); show(state.ids); });
  if (health.auth_required) {
    $("token-box").hidden = false;
    $("token").value = token();
    $("token").addEventListener("change", (e) => setToken(e.target.value));
  }
  $("abort").addEventListener("click", abortShown);
  $("estop").addEventListener("click", estop);
  $("note-form").addEventListener("submit", saveNote);
  $("rig-box").addEventListener("toggle", refreshRigs);
  window.addEventListener("popstate", fromAddress);
  await Promise.all([refreshRigs(), list.refresh()]);
  fromAddress();
  setInterval(() => list.refresh(), 2000);
  setInterval(refreshRigs, 2000);
  setInterval(() => { if ($("rig-box").open && !document.hidden) readIdleRigs($("rig-panel")); }, 1000);
}

export const ready = init().catch((err) => notify(`dashboard failed to start: ${err.message}`, true));
