// The rig panel: per rig, each device's connection, the pressures of a running trial, the
// last error and the recent events (GET /rig/{kind}/status, refreshed with the header).
import { api } from "/static/api.js";

const EVENTS_SHOWN = 5;
const esc = (s) => String(s ?? "").replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
const mark = (ok) => (ok ? `<span class="ok">connected</span>` : `<span class="down">not connected</span>`);

function rigHtml(rig, status) {
  const devices = status.devices.length
    ? status.devices.map((d) => `<li>${d.name} <code>${esc(d.port)}</code>: ${mark(d.connected)}</li>`).join("")
    : `<li>${rig.kind === "sim" ? "simulated: no devices" : "devices open per trial"}</li>`;
  const p = status.pressures_psig;
  const pressures = p
    ? `muscle ${p.muscle.toFixed(2)} · jaw 1 ${p.jaw1.toFixed(2)} · jaw 2 ${p.jaw2.toFixed(2)} · jaw 3 ${p.jaw3.toFixed(2)} psig (t = ${status.pressures_t.toFixed(1)} s)`
    : "– (shown while a trial runs)";
  const activity = status.running_trial_id ? `running trial ${status.running_trial_id}` : "idle";
  const queued = status.queued_trial_ids.length ? `, queued ${status.queued_trial_ids.join(", ")}` : "";
  const events = status.recent_events.slice(0, EVENTS_SHOWN).map((e) =>
    `<li><time>${esc(e.at.slice(11, 19))}</time> ${esc(e.kind)}${e.trial_id ? ` (trial ${e.trial_id})` : ""}: ${esc(e.detail)}</li>`).join("");
  return `<h3>${rig.kind} <small>${esc(rig.name)}</small></h3>
    <ul class="devices">${devices}</ul>
    <p>${activity}${queued}</p>
    <p class="pressures">pressures: ${pressures}</p>
    ${status.last_error ? `<p class="error">last error: ${esc(status.last_error)}</p>` : ""}
    <ul class="events" aria-label="recent events of ${rig.kind}">${events || "<li>no events</li>"}</ul>`;
}

export async function renderRigPanel(box, rigs) {
  const statuses = await Promise.all(rigs.map((r) => api(`/rig/${r.kind}/status`)));
  box.innerHTML = rigs.map((rig, i) => `<div class="rig" data-rig="${rig.kind}">${rigHtml(rig, statuses[i])}</div>`).join("");
}
