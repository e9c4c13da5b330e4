// A trial's steps, column by column (every neuron's activity too), filled from its stream.
import { openStream } from "/static/api.js";

export class TrialData {
  constructor(id, onChange, onError) {
    this.id = id;
    this.onChange = onChange;
    this.onError = onError;
    this.trial = null;
    this.names = [];
    this.neuronIndex = new Map();
    this.commandNeurons = [];
    this.cols = {};
    this.acts = [];
    this.steps = 0;
    this.phases = [];
    this.ended = false;
  }

  open() {
    this.ws = openStream(this.id, (msg) => this.receive(msg),
      (why) => this.onError(`stream of trial ${this.id} closed: ${why}`));
  }

  close() { if (this.ws) this.ws.close(1000); }

  receive(msg) {
    if (msg.type === "trial") {
      this.trial = msg.trial;
      this.names = msg.neuron_names;
      this.neuronIndex = new Map(this.names.map((n, i) => [n, i]));
      this.acts = this.names.map(() => []);
      this.commandNeurons = (msg.command_neurons || []).filter((n) => this.neuronIndex.has(n));
    } else if (msg.type === "steps") {
      for (const step of msg.steps) this.add(step);
    } else if (msg.type === "step") {
      this.add(msg.step);
    } else if (msg.type === "end") {
      this.trial = msg.trial;
      this.ended = true;
    }
    this.onChange(this, msg.type);
  }

  add(step) {
    for (const [key, value] of Object.entries(step)) {
      if (key === "activities") continue;
      (this.cols[key] ||= []).push(value);
    }
    const a = step.activities;
    for (let i = 0; i < this.acts.length; i++) this.acts[i].push(a[i]);
    const last = this.phases[this.phases.length - 1];
    if (last && last.phase === step.phase) last.end_t = step.t;
    else {
      if (last) last.end_t = step.t;
      this.phases.push({ phase: step.phase, start_t: step.t, end_t: step.t });
    }
    this.steps += 1;
  }

  // A column by key: a step field ("f1"), or a neuron's activity ("a:close_grasper").
  col(key) {
    if (key.startsWith("a:")) {
      const i = this.neuronIndex.get(key.slice(2));
      return i === undefined ? [] : this.acts[i];
    }
    return this.cols[key] || [];
  }

  // Phase spans: the stored summary once finished (it has phase IX), else what streamed in.
  phaseSpans() {
    const stored = this.trial?.summary?.phases;
    return stored && stored.length ? stored : this.phases;
  }

  // When phase `number` began (null if this trial never reached it).
  onset(number) {
    const span = this.phaseSpans().find((p) => p.phase === number);
    return span ? span.start_t : null;
  }
}
