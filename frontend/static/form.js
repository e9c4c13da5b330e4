// The start form: every field of POST /trials (preset or custom object, positions, start
// position, seed, pneumatics, time limit, real time, queue).
import { describe, send } from "/static/api.js";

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
    seed: Number(f.get("seed")),
    realtime: f.get("realtime") === "on",
    queue: f.get("queue") === "on",
    options: {
      pneumatics: f.get("pneumatics") === "on",
      max_duration_s: Number(f.get("max_duration_s")),
      start_position: f.get("custom_start") === "on" ? vec(f, "g") : null,
    },
  };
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
  }

  async submit(event) {
    event.preventDefault();
    this.error.textContent = "";
    try {
      this.onStarted(await send("POST", "/trials", requestBody(this.form)));
    } catch (err) {
      this.error.textContent = describe(err);
    }
  }
}
