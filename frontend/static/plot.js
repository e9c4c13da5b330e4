// A small canvas line plot: several traces against time, auto-scaled axes, phase bands.
// Written for this dashboard; redraws at most once per animation frame.

const PHASE_COLOURS = [
  "#f4f1de", "#e0f2f1", "#fff3e0", "#ede7f6", "#e3f2fd", "#fce4ec", "#f1f8e9", "#fffde7", "#eeeeee",
];

export class LinePlot {
  constructor(canvas, { title, unit }) {
    this.canvas = canvas;
    this.title = title;
    this.unit = unit || "";
    this.traces = [];
    this.phases = [];
    this.pending = false;
    this.draws = 0;
    new ResizeObserver(() => this.request()).observe(canvas);
  }

  // traces: [{label, colour, dash, xs: number[], ys: number[]}]
  // phases: [{phase, start, end}] drawn as background bands.
  set(traces, phases) {
    this.traces = traces;
    this.phases = phases || [];
    this.request();
  }

  request() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.draw();
    });
  }

  // Legend entries of the solid traces, wrapped into rows; returns the bottom of the last row.
  legend(g, x0, x1, rowStart) {
    let x = x0, y = 14;
    for (const tr of this.traces) {
      if (tr.dash) continue;
      const width = 18 + g.measureText(tr.label).width;
      if (x + width > x1) { x = rowStart; y += 14; }
      g.fillStyle = tr.colour;
      g.fillRect(x, y - 6, 10, 3);
      g.fillStyle = "#222";
      g.fillText(tr.label, x + 13, y);
      x += width;
    }
    return y;
  }

  bounds() {
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (const tr of this.traces) {
      for (let i = 0; i < tr.xs.length; i++) {
        const x = tr.xs[i], y = tr.ys[i];
        if (y === null || !Number.isFinite(y)) continue;
        if (x < x0) x0 = x;
        if (x > x1) x1 = x;
        if (y < y0) y0 = y;
        if (y > y1) y1 = y;
      }
    }
    if (!Number.isFinite(x0)) return null;
    if (x1 - x0 < 1e-9) x1 = x0 + 1;
    if (y1 - y0 < 1e-9) { y0 -= 0.5; y1 += 0.5; }
    const pad = 0.06 * (y1 - y0);
    return { x0, x1, y0: y0 - pad, y1: y1 + pad };
  }

  draw() {
    const dpr = window.devicePixelRatio || 1;
    const w = this.canvas.clientWidth, h = this.canvas.clientHeight;
    if (w === 0 || h === 0) return;
    this.canvas.width = Math.round(w * dpr);
    this.canvas.height = Math.round(h * dpr);
    const g = this.canvas.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    const left = 52, right = 8, bottom = 22;
    g.font = "12px system-ui, sans-serif";
    g.fillStyle = "#222";
    const title = this.title + (this.unit ? ` (${this.unit})` : "");
    g.fillText(title, left, 14);
    const top = this.legend(g, left + g.measureText(title).width + 16, w - right, left) + 6;
    const pw = w - left - right, ph = h - top - bottom;
    const b = this.bounds();
    g.strokeStyle = "#999";
    g.strokeRect(left, top, pw, ph);
    if (!b) {
      g.fillStyle = "#888";
      g.fillText("no data yet", left + 8, top + 18);
      return;
    }
    const sx = (x) => left + ((x - b.x0) / (b.x1 - b.x0)) * pw;
    const sy = (y) => top + (1 - (y - b.y0) / (b.y1 - b.y0)) * ph;
    for (const band of this.phases) {
      const a = Math.max(sx(band.start), left), z = Math.min(sx(band.end), left + pw);
      if (z <= a) continue;
      g.fillStyle = PHASE_COLOURS[(band.phase - 1) % PHASE_COLOURS.length];
      g.fillRect(a, top + 1, z - a, ph - 2);
      g.fillStyle = "#777";
      if (z - a > 16) g.fillText(romanPhase(band.phase), a + 3, top + 12);
    }
    g.fillStyle = "#444";
    const yTicks = ticks(b.y0, b.y1, 5);
    for (const tick of yTicks) {
      const y = sy(tick);
      g.fillText(formatTick(tick, yTicks), 4, y + 4);
      g.strokeStyle = "#e4e4e4";
      g.beginPath(); g.moveTo(left, y); g.lineTo(left + pw, y); g.stroke();
    }
    const xTicks = ticks(b.x0, b.x1, 8);
    for (const tick of xTicks) {
      g.fillText(formatTick(tick, xTicks), sx(tick) - 8, h - 6);
    }
    for (const tr of this.traces) {
      g.strokeStyle = tr.colour;
      g.lineWidth = 1.5;
      g.setLineDash(tr.dash ? [5, 4] : []);
      g.beginPath();
      let pen = false;
      for (let i = 0; i < tr.xs.length; i++) {
        const y = tr.ys[i];
        if (y === null || !Number.isFinite(y)) { pen = false; continue; }
        if (pen) g.lineTo(sx(tr.xs[i]), sy(y)); else g.moveTo(sx(tr.xs[i]), sy(y));
        pen = true;
      }
      g.stroke();
      g.setLineDash([]);
    }
    this.draws += 1;
    this.canvas.dataset.draws = String(this.draws);
    this.canvas.dataset.points = String(this.traces.reduce((n, tr) => n + tr.xs.length, 0));
  }
}

function ticks(lo, hi, count) {
  const step = niceStep((hi - lo) / count);
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-12; v += step) out.push(v);
  return out;
}

function niceStep(raw) {
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  const m = raw / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

// Enough decimals to tell neighbouring ticks apart, and an exact "0".
function formatTick(v, all) {
  const step = all.length > 1 ? Math.abs(all[1] - all[0]) : 1;
  if (Math.abs(v) < step * 1e-6) return "0";
  const decimals = Math.max(0, Math.min(6, -Math.floor(Math.log10(step) + 1e-9)));
  return v.toFixed(decimals);
}

export function romanPhase(n) {
  return ["I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX"][n - 1] || String(n);
}
