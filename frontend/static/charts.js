// One uPlot chart per panel: drag to zoom, double-click to reset, hover read-out in the
// legend, legend entries that toggle traces, a cursor shared by all charts of the view,
// phase bands I-IX drawn on the canvas (one row per trial in a comparison), a threshold
// line, and a PNG download. Time is the x axis unless the panel names another (axes.x:
// label, legend, digits, optional range function); a trace may be drawn as points only.
import uPlot from "/vendor/uplot/uPlot.esm.js";
import { COMMANDED_DASH, RUN_DASHES, roman } from "/static/palette.js";

const HEIGHT = 210;
const BAND_FILL = ["rgba(120,144,156,0.13)", "rgba(120,144,156,0.04)"];
const ROW_FILL = ["rgba(120,144,156,0.38)", "rgba(120,144,156,0.16)"];
const BAND_ROW = 14;

function fmt(v) {
  if (v == null || Number.isNaN(v)) return "–";
  const a = Math.abs(v);
  return a >= 100 ? v.toFixed(1) : a >= 1 ? v.toFixed(2) : v.toFixed(3);
}

// Where each trial's phase bands go: the whole plot for one trial; in a comparison one row
// per trial along the top (the first trial's on top).
function bandRows(u, count) {
  const { top, height } = u.bbox;
  if (count <= 1) return [{ top, height }];
  const h = Math.min(BAND_ROW * (devicePixelRatio || 1), height / count);
  return Array.from({ length: count }, (_, k) => ({ top: top + k * h, height: h }));
}

// Shade the phases; in a comparison also mark each trial's phase onsets across the plot in
// that trial's line style. The element's data-bands says what was drawn ("id:bands,...").
function bandsHook(view, element) {
  return (u) => {
    const { ctx, bbox } = u;
    const runs = view.bands();
    const rows = bandRows(u, runs.length);
    const px = devicePixelRatio || 1;
    ctx.save();
    ctx.beginPath();
    ctx.rect(bbox.left, bbox.top, bbox.width, bbox.height);
    ctx.clip();
    runs.forEach((run, r) => run.spans.forEach((b, k) => {
      const x0 = u.valToPos(b.start, "x", true);
      const x1 = Math.max(u.valToPos(b.end, "x", true), x0 + 2);
      ctx.fillStyle = (runs.length > 1 ? ROW_FILL : BAND_FILL)[k % 2];
      ctx.fillRect(x0, rows[r].top, x1 - x0, rows[r].height);
      if (runs.length > 1) {
        ctx.strokeStyle = "rgba(55,71,79,0.55)";
        ctx.lineWidth = px;
        ctx.setLineDash((RUN_DASHES[r % RUN_DASHES.length] || []).map((d) => d * px));
        ctx.beginPath();
        ctx.moveTo(x0, rows[r].top);
        ctx.lineTo(x0, bbox.top + bbox.height);
        ctx.stroke();
      }
    }));
    ctx.restore();
    element.dataset.bands = runs.map((run) => `${run.id}:${run.spans.length}`).join(",");
  };
}

function labelsHook(view, panel) {
  return (u) => {
    const { ctx, bbox } = u;
    const px = devicePixelRatio || 1;
    const runs = view.bands();
    const rows = bandRows(u, runs.length);
    ctx.save();
    ctx.font = `${(runs.length > 1 ? 10 : 11) * px}px system-ui, sans-serif`;
    ctx.fillStyle = "#37474f";
    ctx.textAlign = "center";
    ctx.textBaseline = runs.length > 1 ? "middle" : "top";
    runs.forEach((run, r) => {
      const y = runs.length > 1 ? rows[r].top + rows[r].height / 2 : bbox.top + 2 * px;
      for (const b of run.spans) {
        const x0 = u.valToPos(b.start, "x", true);
        const x1 = u.valToPos(b.end, "x", true);
        const mid = (Math.max(x0, bbox.left) + Math.min(x1, bbox.left + bbox.width)) / 2;
        if (x1 - x0 > 14 * px && mid > bbox.left && mid < bbox.left + bbox.width) ctx.fillText(roman(b.phase), mid, y);
      }
      if (runs.length > 1) {
        ctx.textAlign = "right";
        ctx.fillText(`#${run.id}`, bbox.left + bbox.width - 3 * px, y);
        ctx.textAlign = "center";
      }
    });
    if (panel.threshold) {
      const y = u.valToPos(panel.threshold.value, "y", true);
      ctx.strokeStyle = "#455a64";
      ctx.setLineDash([3 * px, 3 * px]);
      ctx.lineWidth = px;
      ctx.beginPath();
      ctx.moveTo(bbox.left, y);
      ctx.lineTo(bbox.left + bbox.width, y);
      ctx.stroke();
      ctx.textAlign = "right";
      ctx.textBaseline = "bottom";
      ctx.fillText(panel.threshold.label, bbox.left + bbox.width - 4 * px, y - 2 * px);
    }
    ctx.restore();
  };
}

function minRange(bounds) {
  return bounds ? (u, min, max) => [Math.min(bounds[0], min ?? bounds[0]), Math.max(bounds[1], max ?? bounds[1])] : undefined;
}

export class Chart {
  // view: { runs(), bands() ([{id, spans}] per run), selected, syncKey, onCursor(t) }; the
  // element gets data-* for tests.
  constructor(panel, element, view) {
    this.panel = panel;
    this.element = element;
    this.view = view;
    this.draws = 0;
    this.zoomed = false;
    this.host = element.querySelector(".chart");
    element.querySelector(".png").addEventListener("click", () => this.downloadPng());
    new ResizeObserver(() => this.resize()).observe(this.host);
  }

  // The series of every run: run k of a comparison gets the k-th line style.
  series() {
    const runs = this.view.runs();
    const out = [];
    runs.forEach((run, k) => {
      for (const trace of this.panel.traces(run.data, this.view.selected)) {
        if (trace.commanded && runs.length > 1) continue;
        const dash = runs.length > 1 ? RUN_DASHES[k % RUN_DASHES.length] : trace.commanded ? COMMANDED_DASH : null;
        out.push({
          key: trace.key, run: k,
          opts: {
            label: runs.length > 1 ? `${trace.label} · #${run.data.id}` : trace.label,
            stroke: trace.colour, width: trace.commanded ? 1.2 : 1.6, scale: trace.scale,
            spanGaps: runs.length > 1 || Boolean(trace.spanGaps), value: (u, v) => fmt(v), ...(dash ? { dash } : {}),
            ...(trace.points ? { paths: () => null, points: { show: true, size: 5, fill: trace.colour } } : {}),
          },
        });
      }
    });
    return out;
  }

  build() {
    if (this.plot) this.plot.destroy();
    this.layout = this.series();
    const x = this.panel.axes.x ?? { label: "time (s)", legend: "t (s)", digits: 1 };
    const axes = [{ label: x.label, labelSize: 18, size: 34 }, { label: this.panel.axes.y, labelSize: 18, scale: "y" }];
    const scales = { x: { time: false, ...(x.range ? { range: x.range } : {}) }, y: { range: minRange(this.panel.range?.y) } };
    if (this.panel.axes.z) {
      axes.push({ label: this.panel.axes.z, labelSize: 18, scale: "z", side: 1, grid: { show: false } });
      scales.z = {};
    }
    const opts = {
      width: Math.max(this.host.clientWidth, 200), height: HEIGHT,
      scales, axes,
      series: [{ label: x.legend, value: (u, v) => (v == null ? "–" : v.toFixed(x.digits)) }, ...this.layout.map((s) => s.opts)],
      cursor: { sync: { key: this.view.syncKey, setSeries: false }, drag: { x: true, y: false } },
      legend: { live: true },
      hooks: {
        drawClear: [bandsHook(this.view, this.element)],
        draw: [labelsHook(this.view, this.panel), () => this.drawn()],
        setScale: [(u, key) => { if (key === "x") this.noteScale(u); }],
        setCursor: [(u) => { if (u.cursor.idx != null) this.view.onCursor(u.data[0][u.cursor.idx]); }],
      },
    };
    this.plot = new uPlot(opts, this.assemble(), this.host);
  }

  // uPlot's aligned columns: one run as is, several joined on the union of their times.
  assemble() {
    const runs = this.view.runs();
    const tables = runs.map((run, k) => {
      const t = run.data.col("t");
      const xs = run.offset ? t.map((v) => v - run.offset) : t;
      return [xs, ...this.layout.filter((s) => s.run === k).map((s) => run.data.col(s.key))];
    });
    if (tables.length === 1) return tables[0];
    return uPlot.join(tables);
  }

  update() {
    if (!this.plot) return;
    this.plot.setData(this.assemble(), !this.zoomed);
  }

  noteScale(u) {
    const xs = u.data[0];
    const { min, max } = u.scales.x;
    if (xs.length > 1) this.zoomed = min > xs[0] + 1e-9 || max < xs[xs.length - 1] - 1e-9;
    this.element.dataset.xmin = min;
    this.element.dataset.xmax = max;
  }

  drawn() {
    this.draws += 1;
    this.element.dataset.draws = this.draws;
    this.element.dataset.points = this.plot ? this.plot.data[0].length : 0;
  }

  resize() {
    if (this.plot && this.host.clientWidth > 0) this.plot.setSize({ width: this.host.clientWidth, height: HEIGHT });
  }

  // Move this chart's cursor to time t (the others follow through the sync group).
  showTime(t) {
    if (!this.plot) return;
    const left = this.plot.valToPos(t, "x");
    if (Number.isFinite(left)) this.plot.setCursor({ left, top: this.plot.bbox.height / (2 * devicePixelRatio) });
  }

  // The canvas with a title and the legend of visible traces, as a PNG file.
  downloadPng() {
    const src = this.plot.ctx.canvas;
    const px = devicePixelRatio || 1;
    const shown = this.plot.series.slice(1).filter((s) => s.show);
    const rows = Math.ceil(shown.length / 4);
    const out = document.createElement("canvas");
    out.width = src.width;
    out.height = src.height + (28 + 18 * rows) * px;
    const ctx = out.getContext("2d");
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, out.width, out.height);
    ctx.fillStyle = "#111";
    ctx.font = `600 ${14 * px}px system-ui, sans-serif`;
    ctx.fillText(`${this.panel.title} · ${this.view.caption()}`, 8 * px, 18 * px);
    ctx.drawImage(src, 0, 26 * px);
    ctx.font = `${11 * px}px system-ui, sans-serif`;
    shown.forEach((s, i) => {
      const x = (8 + (i % 4) * (src.width / px / 4)) * px;
      const y = src.height + (26 + 14 + 18 * Math.floor(i / 4)) * px;
      ctx.fillStyle = s.stroke();
      ctx.fillRect(x, y - 8 * px, 14 * px, 3 * px);
      ctx.fillStyle = "#111";
      ctx.fillText(s.label, x + 18 * px, y);
    });
    const link = document.createElement("a");
    link.download = `${this.view.fileStem()}-${this.panel.id}.png`;
    link.href = out.toDataURL("image/png");
    link.click();
  }
}
