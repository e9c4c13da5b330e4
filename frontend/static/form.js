// The start form: every field of POST /trials (controller version, grasp mode and its
// parameters, preset or custom object, positions, start position, seed, pneumatics, time
// limit, real time, queue).
import { describe, send } from "/static/api.js";

const BUSY_RETRIES = 50;
const BUSY_WAIT_MS = 200;
const vec = (f, prefix) => ["x", "y", "z"].map((a) => Number(f.get(`${prefix}${a}`)));

// The POST /trials body the form describes (sizes and masses converted to SI units).
export function requestBody(form) {
  const f = new FormData(form);
  const custom = f.get("object") === "custom";
  const body = {
    rig: f.get("rig"),
    object: custom
      ? {
        shape: f.get("shape"),
        size: vec(f, "s").map((mm) => mm / 1000),
        mass_kg: Number(f.get("mass_g")) / 1000,
        friction: Number(f.get("friction")),
      }
      : f.get("object"),
    object_position: vec(f, "o"),
    target_position: vec(f, "t"),
    ...(f.get("controller") ? { controller: f.get("controller") } : {}),
    ...(f.get("grasp_mode") ? { grasp_mode: f.get("grasp_mode") } : {}),
    seed: Number(f.get("seed")),
    realtime: f.get("realtime") === "on",
    queue: f.get("queue") === "on",
    options: {
      pneumatics: f.get("pneumatics") === "on",
      max_duration_s: Number(f.get("max_duration_s")),
      start_position: f.get("custom_start") === "on" ? vec(f, "g") : null,
    },
  };
  for (const input of form.querySelectorAll("#mode-parameters input:enabled")) body.options[input.name] = Number(input.value);
  return body;
}

export class StartForm {
  // onStarted(trial) opens the new trial; onError(msg) shows why it was refused.
  constructor(form, onStarted) {
    this.form = form;
    this.onStarted = onStarted;
    this.error = form.querySelector(".error");
    form.addEventListener("submit", (event) => this.submit(event));
    form.object.addEventListener("change", () => this.sync());
    form.custom_start.addEventListener("change", () => this.sync());
    form.grasp_mode.addEventListener("change", () => this.sync());
    this.sync();
  }

  // The controller versions and the grasp modes with their parameters (GET /controller/versions).
  fillControllers({ versions, grasp_modes: modes }) {
    for (const v of versions) this.form.controller.add(new Option(v.default ? `${v.name} (default)` : v.name, v.name, v.default, v.default));
    for (const m of modes) this.form.grasp_mode.add(new Option(m.name, m.name));
    const params = new Map(modes.flatMap((m) => m.parameters.map((p) => [p.name, { ...p, modes: modes.filter((o) => o.parameters.some((q) => q.name === p.name)).map((o) => o.name) }])));
    this.form.querySelector("#mode-parameters").innerHTML = [...params.values()].map((p) =>
      `<label data-modes="${p.modes.join(" ")}" title="${p.description}">${p.name.replaceAll("_", " ")}
        <input name="${p.name}" type="number" min="${p.minimum}" max="${p.maximum}" step="any" value="${p.default}"></label>
        <small data-modes="${p.modes.join(" ")}">${p.minimum}..${p.maximum}</small>`).join("");
    this.sync();
  }

  fill(rigs, presets) {
    if (this.form.rig.options.length) return;
    for (const r of rigs) this.form.rig.add(new Option(r.kind, r.kind));
    for (const name of Object.keys(presets)) this.form.object.add(new Option(name, name), this.form.object.options.length - 1);
    this.form.object.value = Object.keys(presets)[0] || "custom";
    this.sync();
  }

  // Show the custom object's fields and the start position only when they apply.
  sync() {
    this.form.querySelector("#custom-object").hidden = this.form.object.value !== "custom";
    this.form.querySelector("#start-position").disabled = !this.form.custom_start.checked;
    for (const el of this.form.querySelectorAll("#mode-parameters [data-modes]")) {
      const used = el.dataset.modes.split(" ").includes(this.form.grasp_mode.value);
      el.hidden = !used;
      const input = el.querySelector("input");
      if (input) input.disabled = !used;
    }
  }

  // A rig held for a moment by a bring-up job (the rig panel's reading: a negative job id)
  // is retried for up to BUSY_RETRIES x BUSY_WAIT_MS; any other refusal is shown.
  async submit(event) {
    event.preventDefault();
    this.error.textContent = "";
    for (let attempt = 1; ; attempt++) {
      try {
        this.onStarted(await send("POST", "/trials", requestBody(this.form)));
        return;
      } catch (err) {
        const held = err.status === 409 && err.body?.detail?.running_trial_id < 0;
        if (!held || attempt >= BUSY_RETRIES) { this.error.textContent = describe(err); return; }
        await new Promise((resolve) => { setTimeout(resolve, BUSY_WAIT_MS); });
      }
    }
  }
}
