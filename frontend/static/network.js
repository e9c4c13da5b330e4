// The SNS live: a neuron explorer (every neuron by layer; ticked ones are plotted) and an SVG
// diagram of layers, neurons and synapses, each neuron filled by its activity at the cursor.
import { pretty } from "/static/palette.js";

const SVG = "http://www.w3.org/2000/svg";
const ROW = 13;
const TOP = 34;
const KIND_STYLE = {
  excitatory: { stroke: "#2e7d32", dash: "" },
  inhibitory: { stroke: "#c62828", dash: "4 3" },
  shunting: { stroke: "#1565c0", dash: "1 3" },
};

function el(name, attrs, parent) {
  const node = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

// white (0) to deep orange (1)
function heat(a) {
  const v = Math.max(0, Math.min(1, a));
  return `rgb(${255 - 25 * v}, ${255 - 160 * v}, ${255 - 235 * v})`;
}

export class NetworkView {
  // onSelect(names) is told the ticked neurons whenever the selection changes.
  constructor(explorer, diagram, network, onSelect) {
    this.network = network;
    this.onSelect = onSelect;
    this.circles = new Map();
    this.buildExplorer(explorer);
    this.buildDiagram(diagram);
  }

  buildExplorer(box) {
    box.innerHTML = this.network.layers.filter((l) => l.recorded).map((layer) =>
      `<fieldset><legend>${layer.title} (${layer.neurons.length})</legend>${layer.neurons.map((n) =>
        `<label><input type="checkbox" value="${n}"> ${pretty(n)}</label>`).join("")}</fieldset>`).join("");
    this.boxes = [...box.querySelectorAll("input")];
    for (const b of this.boxes) b.addEventListener("change", () => this.onSelect(this.selected()));
  }

  selected() { return this.boxes.filter((b) => b.checked).map((b) => b.value); }

  // Tick exactly `names` (unknown names are ignored), as an address asks.
  select(names) {
    for (const b of this.boxes) b.checked = names.includes(b.value);
    this.onSelect(this.selected());
  }

  toggle(name) {
    const box = this.boxes.find((b) => b.value === name);
    if (!box) return;
    box.checked = !box.checked;
    this.onSelect(this.selected());
  }

  buildDiagram(holder) {
    const layers = this.network.layers;
    const tallest = Math.max(...layers.map((l) => l.neurons.length));
    const colWidth = 150;
    const width = colWidth * layers.length;
    const height = TOP + tallest * ROW + 10;
    const svg = el("svg", { viewBox: `0 0 ${width} ${height}`, role: "img", "aria-label": "SNS network diagram" });
    const pos = new Map();
    layers.forEach((layer, i) => {
      const x = 14 + i * colWidth;
      const y0 = TOP + ((tallest - layer.neurons.length) * ROW) / 2;
      layer.neurons.forEach((n, k) => pos.set(n, { x, y: y0 + k * ROW }));
      const head = el("text", { x, y: 14, class: "layer" }, svg);
      head.textContent = `${layer.title} (${layer.neurons.length})`;
    });
    const edges = el("g", { class: "synapses" }, svg);
    for (const s of this.network.synapses) {
      const a = pos.get(s.pre), b = pos.get(s.post);
      if (!a || !b) continue;
      const style = KIND_STYLE[s.kind];
      const bend = a.x === b.x ? 40 : (b.x - a.x) / 2;
      el("path", {
        d: `M${a.x},${a.y} C${a.x + bend},${a.y} ${b.x - bend},${b.y} ${b.x},${b.y}`,
        stroke: style.stroke, "stroke-dasharray": style.dash, class: `synapse ${s.kind}`,
        "data-pre": s.pre, "data-post": s.post,
      }, edges);
    }
    const nodes = el("g", { class: "neurons" }, svg);
    layers.forEach((layer) => layer.neurons.forEach((n) => {
      const { x, y } = pos.get(n);
      const g = el("g", { class: "neuron", "data-name": n, tabindex: layer.recorded ? 0 : -1 }, nodes);
      const c = el("circle", { cx: x, cy: y, r: 5, fill: layer.recorded ? heat(0) : "#cfd8dc" }, g);
      const label = el("text", { x: x + 8, y: y + 3 }, g);
      label.textContent = n;
      const title = el("title", {}, g);
      title.textContent = n;
      if (layer.recorded) {
        this.circles.set(n, { circle: c, title });
        g.addEventListener("click", () => this.toggle(n));
        g.addEventListener("keydown", (e) => { if (e.key === "Enter" || e.key === " ") { e.preventDefault(); this.toggle(n); } });
      }
    }));
    holder.replaceChildren(svg);
    this.svg = svg;
  }

  // Fill every neuron by its activity in step `index` of `data` (a TrialData).
  show(data, index) {
    if (!data || index == null || index < 0) return;
    for (const [name, { circle, title }] of this.circles) {
      const a = data.col(`a:${name}`)[index];
      if (a === undefined) continue;
      circle.setAttribute("fill", heat(a));
      circle.dataset.activity = a.toFixed(3);
      title.textContent = `${name}: ${a.toFixed(3)}`;
    }
    this.svg.dataset.t = data.col("t")[index];
  }
}

// The index of the last step at or before time t (binary search; t ascending).
export function stepAt(ts, t) {
  let lo = 0, hi = ts.length - 1;
  if (hi < 0) return -1;
  if (t >= ts[hi]) return hi;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (ts[mid] <= t) lo = mid; else hi = mid - 1;
  }
  return lo;
}
