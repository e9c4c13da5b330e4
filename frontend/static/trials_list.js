// The trials list: the latest trials with their notes, sorted and filtered by any column in
// the browser. A filter is a substring of the cell, or ">x" / "<x" for numbers.
import { api } from "/static/api.js";
import { objectName } from "/static/trial_view.js";

const FETCH_LIMIT = 500;
const esc = (s) => String(s ?? "").replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);

export const COLUMNS = [
  { key: "id", label: "id", value: (t) => t.id, numeric: true },
  { key: "object", label: "object", value: (t) => objectName(t) },
  { key: "rig", label: "rig", value: (t) => t.rig },
  { key: "status", label: "status", value: (t) => t.status },
  { key: "success", label: "success", value: (t) => (t.summary ? (t.summary.success ? "yes" : "no") : "") },
  { key: "sim", label: "sim (s)", value: (t) => t.summary?.duration_s ?? null, numeric: true, digits: 1 },
  { key: "wall", label: "wall (s)", value: (t) => t.summary?.wall_time_s ?? null, numeric: true, digits: 1 },
  { key: "started", label: "started at", value: (t) => (t.started_at || "").replace("T", " ").slice(0, 19) },
  { key: "note", label: "note", value: (t) => t.note || "" },
];

function matches(col, value, filter) {
  if (!filter) return true;
  const f = filter.trim();
  if (col.numeric && /^[<>]=?\s*-?\d/.test(f)) {
    if (value == null) return false;
    const bound = Number(f.replace(/^[<>]=?\s*/, ""));
    if (f.startsWith(">=")) return value >= bound;
    if (f.startsWith("<=")) return value <= bound;
    return f.startsWith(">") ? value > bound : value < bound;
  }
  return String(value ?? "").toLowerCase().includes(f.toLowerCase());
}

export class TrialsList {
  // handlers: { open(id), toggleCompare(id), selected(): id|null, comparing(): ids, error(msg) }
  constructor(table, handlers) {
    this.table = table;
    this.handlers = handlers;
    this.trials = [];
    this.sort = { key: "id", desc: true };
    this.filters = {};
    this.renderHead();
  }

  renderHead() {
    const head = this.table.querySelector("thead");
    head.innerHTML = `<tr>${COLUMNS.map((c) => `<th scope="col"><button type="button" class="sort" data-key="${c.key}">${c.label}</button></th>`).join("")}<th scope="col">compare</th></tr>` +
      `<tr class="filters">${COLUMNS.map((c) => `<td><input type="search" data-key="${c.key}" aria-label="filter by ${c.label}" placeholder="${c.numeric ? "&gt;x, &lt;x" : "filter"}"></td>`).join("")}<td></td></tr>`;
    head.querySelectorAll("button.sort").forEach((b) => b.addEventListener("click", () => {
      const key = b.dataset.key;
      this.sort = { key, desc: this.sort.key === key ? !this.sort.desc : false };
      this.render();
    }));
    head.querySelectorAll("input").forEach((input) => input.addEventListener("input", () => {
      this.filters[input.dataset.key] = input.value;
      this.render();
    }));
  }

  async refresh() {
    try {
      const [page, notes] = await Promise.all([api(`/trials?limit=${FETCH_LIMIT}`), api("/notes")]);
      const trials = page.items.map((t) => ({ ...t, note: notes[t.id] || "" }));
      const key = JSON.stringify([page.total, trials]);
      if (key === this.key) return; // unchanged: leave the rows (and the frame budget) alone
      this.key = key;
      this.trials = trials;
      this.total = page.total;
      this.render();
    } catch (err) {
      this.handlers.error(`trials: ${err.message}`);
    }
  }

  visible() {
    const col = COLUMNS.find((c) => c.key === this.sort.key);
    const rows = this.trials.filter((t) => COLUMNS.every((c) => matches(c, c.value(t), this.filters[c.key])));
    const dir = this.sort.desc ? -1 : 1;
    return rows.sort((a, b) => {
      const x = col.value(a), y = col.value(b);
      if (x == null || y == null) return x == null ? (y == null ? 0 : 1) : -1;
      return (col.numeric ? x - y : String(x).localeCompare(String(y))) * dir || (a.id - b.id) * dir;
    });
  }

  render() {
    this.table.querySelectorAll("button.sort").forEach((b) => {
      const active = b.dataset.key === this.sort.key;
      b.closest("th").setAttribute("aria-sort", active ? (this.sort.desc ? "descending" : "ascending") : "none");
    });
    const selected = this.handlers.selected();
    const comparing = this.handlers.comparing();
    const body = this.table.querySelector("tbody");
    body.innerHTML = "";
    for (const t of this.visible()) {
      const tr = document.createElement("tr");
      tr.dataset.id = t.id;
      if (selected === t.id) tr.className = "selected";
      tr.innerHTML = COLUMNS.map((c) => {
        const v = c.value(t);
        const text = v == null ? "" : c.digits ? v.toFixed(c.digits) : v;
        const cls = c.key === "status" ? ` class="status-${t.status}"` : c.key === "note" ? ` class="note" title="${esc(v)}"` : "";
        return `<td${cls}>${c.key === "id" ? `<a href="/?trial=${t.id}" class="open">${t.id}</a>` : esc(text)}</td>`;
      }).join("") + `<td><input type="checkbox" class="cmp" aria-label="compare trial ${t.id}" ${comparing.includes(t.id) ? "checked" : ""}></td>`;
      tr.addEventListener("click", (event) => {
        if (event.target.classList.contains("cmp")) { this.handlers.toggleCompare(t.id); return; }
        event.preventDefault();
        this.handlers.open(t.id);
      });
      body.appendChild(tr);
    }
    const shown = body.children.length;
    this.table.querySelector("caption").textContent = `${shown} shown of ${this.total ?? 0} trials` +
      (this.total > FETCH_LIMIT ? ` (the latest ${FETCH_LIMIT} are listed)` : "");
  }
}
