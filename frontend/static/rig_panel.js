// The rig panel: per rig, each device's connection, the pressures of a running trial, the
// last error and the recent events (GET /rig/{kind}/status, refreshed with the header), and
// for the virtual and hardware rigs the bring-up controls (POST /rig/{kind}/bringup) and,
// while the rig is idle, its position and pressures read about once a second
// (GET /rig/{kind}/reading). The controls are built once per rig so a refresh keeps what
// was typed and the last answer; a control waits for a reading in flight, and no reading
// starts while a control runs.
import { api, describe, send } from "/static/api.js";

const EVENTS_SHOWN = 5;
const STEPS_MM = [0.1, 1, 10, 50];
const esc = (s) => String(s ?? "").replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
const mark = (ok) => (ok ? `<span class="ok">connected</span>` : `<span class="down">not connected</span>`);

function statusHtml(rig, status) {
  const devices = status.devices.length
    ? status.devices.map((d) => `<li>${d.name} <code>${esc(d.port)}</code>: ${mark(d.connected)}</li>`).join("")
    : `<li>${rig.kind === "sim" ? "simulated: no devices" : "devices open per trial"}</li>`;
  const p = status.pressures_psig;
  const pressures = p
    ? `muscle ${p.muscle.toFixed(2)} · jaw 1 ${p.jaw1.toFixed(2)} · jaw 2 ${p.jaw2.toFixed(2)} · jaw 3 ${p.jaw3.toFixed(2)} psig (t = ${status.pressures_t.toFixed(1)} s)`
    : "– (idle: see the reading below)";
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

function controlsHtml(kind) {
  const jog = ["x", "y", "z"].map((a) => ["-", "+"].map((s) =>
    `<button type="button" data-jog="${a}" data-sign="${s}1" aria-label="jog ${a} ${s}">${a.toUpperCase()}${s === "-" ? "−" : "+"}</button>`).join("")).join("");
  const ports = ["muscle", "jaw1", "jaw2", "jaw3"].map((p) => `<option>${p}</option>`).join("");
  const mm = (n) => `<label>${n} <input name="${n}" type="number" step="0.1" placeholder="mm" aria-label="go to ${n} (mm)"></label>`;
  return `<fieldset class="bringup" aria-label="bring-up controls of ${kind}">
    <legend>bring-up <small>(Marlin mm; refused while a trial runs)</small></legend>
    <div class="row"><button type="button" data-action="home">Home</button>
      <label>step <select name="step" aria-label="jog step (mm)">${STEPS_MM.map((s) => `<option ${s === 10 ? "selected" : ""}>${s}</option>`).join("")}</select> mm</label></div>
    <div class="row jog">${jog}</div>
    <div class="row">${mm("x")}${mm("y")}${mm("z")}<button type="button" data-action="goto">Go</button></div>
    <div class="row"><select name="port" aria-label="port">${ports}</select>
      <label><input name="psig" type="number" min="0" step="0.1" value="1" aria-label="set-point (psig)"> psig</label>
      <button type="button" data-action="pressure">Set</button>
      <button type="button" data-action="vent">Vent all</button>
      <button type="button" data-action="prepare_jaws">Prepare jaws</button></div>
    <p class="bringup-out" role="status"></p>
  </fieldset>`;
}

function request(form, button) {
  const value = (name) => Number(form.querySelector(`[name=${name}]`).value);
  if (button.dataset.jog) {
    return { action: "jog", axis: button.dataset.jog, step_mm: Number(button.dataset.sign) * value("step") };
  }
  const action = button.dataset.action;
  if (action === "goto") {
    if (["x", "y", "z"].some((n) => form.querySelector(`[name=${n}]`).value === "")) throw new Error("go to: enter x, y and z (mm)");
    return { action, x_mm: value("x"), y_mm: value("y"), z_mm: value("z") };
  }
  if (action === "pressure") return { action, port: form.querySelector("[name=port]").value, psig: value("psig") };
  return { action };
}

function readingHtml(out) {
  const [x, y, z] = out.position_mm.map((v) => v.toFixed(3));
  const p = out.pressures_psig;
  return `<span class="position">position ${x}, ${y}, ${z} mm</span> · pressures muscle ${p.muscle.toFixed(2)},
    jaws ${p.jaw1.toFixed(2)}, ${p.jaw2.toFixed(2)}, ${p.jaw3.toFixed(2)} psig`;
}

function outcomeHtml(out) {
  return `${readingHtml(out)}<br>sent: <code>${out.sent.map(esc).join("</code>, <code>")}</code>`;
}

function wireControls(kind, form, div) {
  const out = form.querySelector(".bringup-out");
  form.addEventListener("click", async (event) => {
    const button = event.target.closest("button");
    if (!button) return;
    const buttons = [...form.querySelectorAll("button")];
    buttons.forEach((b) => { b.disabled = true; });
    out.className = "bringup-out";
    out.textContent = `${button.textContent}…`;
    div.dataset.control = "1";
    try {
      await div.reading;
      const result = await send("POST", `/rig/${kind}/bringup`, request(form, button));
      out.innerHTML = outcomeHtml(result);
      ["x", "y", "z"].forEach((n, i) => { const input = form.querySelector(`[name=${n}]`); if (input.value === "") input.value = result.position_mm[i]; });
    } catch (err) {
      out.className = "bringup-out error";
      out.textContent = `${err.status ?? ""} ${describe(err)}`;
    } finally {
      buttons.forEach((b) => { b.disabled = false; });
      delete div.dataset.control;
    }
  });
}

function rigBox(box, rig) {
  let div = box.querySelector(`.rig[data-rig="${rig.kind}"]`);
  if (!div) {
    div = document.createElement("div");
    div.className = "rig";
    div.dataset.rig = rig.kind;
    const reading = `<p class="reading" role="status" aria-label="reading of ${rig.kind}"></p>`;
    div.innerHTML = `<div class="status"></div>${rig.kind === "sim" ? "" : reading + controlsHtml(rig.kind)}`;
    if (rig.kind !== "sim") wireControls(rig.kind, div.querySelector(".bringup"), div);
    box.append(div);
  }
  return div;
}

export async function renderRigPanel(box, rigs) {
  const statuses = await Promise.all(rigs.map((r) => api(`/rig/${r.kind}/status`)));
  rigs.forEach((rig, i) => {
    const div = rigBox(box, rig);
    const s = statuses[i];
    div.querySelector(".status").innerHTML = statusHtml(rig, s);
    div.dataset.idle = String(!s.running_trial_id && !s.queued_trial_ids.length);
    const reading = div.querySelector(".reading");
    if (reading) reading.hidden = div.dataset.idle !== "true";
  });
}

// Read every idle serial rig once (GET /rig/{kind}/reading), skipping a rig with a control
// or a reading in flight; a rig that became busy (409) is left to the status refresh.
export function readIdleRigs(box) {
  for (const div of box.querySelectorAll(".rig")) {
    const out = div.querySelector(".reading");
    if (!out || div.dataset.idle !== "true" || div.dataset.control || div.dataset.pending) continue;
    div.dataset.pending = "1";
    div.reading = api(`/rig/${div.dataset.rig}/reading`).then((r) => {
      out.className = "reading";
      out.innerHTML = `idle reading at ${new Date().toLocaleTimeString()}: ${readingHtml(r)}`;
    }, (err) => {
      if (err.status === 409 && err.body?.error === "rig_busy") return;
      out.className = "reading error";
      out.textContent = `reading: ${describe(err)}`;
    }).finally(() => { delete div.dataset.pending; });
  }
}
