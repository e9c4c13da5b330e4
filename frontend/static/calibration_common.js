// What the calibration wizard's modules share: the API (with the session's token), DOM
// helpers, number formatting and the live stream of a calibration run.
export const $ = (id) => document.getElementById(id);

export const fmt = (v, digits = 4) => (v === null || v === undefined || Number.isNaN(v) ? "–" : Number(v).toPrecision(digits));

export function token() { return sessionStorage.getItem("grasper-token") || ""; }

export async function api(path, { method = "GET", body, type } = {}) {
  const headers = {};
  if (type) headers["Content-Type"] = type;
  if (token()) headers.Authorization = `Bearer ${token()}`;
  const response = await fetch(path, { method, headers, body });
  const json = response.headers.get("content-type")?.includes("json") ? await response.json() : null;
  if (!response.ok) throw new Error(json?.message || `${response.status} ${response.statusText}`);
  return json;
}

export function el(tag, text, attrs = {}) {
  const node = document.createElement(tag);
  if (text !== undefined) node.textContent = text;
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  return node;
}

// A run's WebSocket: onState(state) for every {"type": kind, kind: state} message.
export function follow(path, onState) {
  const proto = location.protocol === "https:" ? "wss" : "ws";
  const socket = new WebSocket(`${proto}://${location.host}${path}/stream`, token() ? ["bearer", token()] : []);
  socket.onmessage = (event) => { const msg = JSON.parse(event.data); onState(msg[msg.type]); };
  return socket;
}

// POST a command to a run; the answer (its new state) goes to onState, an error to errorBox.
export async function command(path, onState, errorBox, payload) {
  errorBox.textContent = "";
  try {
    const state = await api(path, { method: "POST", body: payload && JSON.stringify(payload), type: payload && "application/json" });
    onState(state);
  } catch (err) {
    errorBox.textContent = err.message;
  }
}

// Start a run (POST the plan to path) and follow its stream, every state to onState; the
// stream of the previous run started on path is closed. The run's id, or null (the error
// in errorBox).
const streams = new Map();
export async function startRun(path, plan, onState, errorBox) {
  errorBox.textContent = "";
  try {
    const run = await api(path, { method: "POST", body: JSON.stringify(plan), type: "application/json" });
    onState(run);
    streams.get(path)?.close(1000);
    streams.set(path, follow(`${path}/${run.id}`, onState));
    return run.id;
  } catch (err) {
    errorBox.textContent = err.message;
    return null;
  }
}

export const FINAL = ["finished", "aborted", "failed"];
