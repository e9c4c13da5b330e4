// Talking to the supervisor: JSON requests with the bearer token, and the trial streams.
export function token() { return sessionStorage.getItem("grasper-token") || ""; }

export function setToken(value) { sessionStorage.setItem("grasper-token", value); }

// `type`: true for a JSON body, a content type for another body, false for none.
export function headers(type) {
  const h = type ? { "Content-Type": type === true ? "application/json" : type } : {};
  if (token()) h.Authorization = `Bearer ${token()}`;
  return h;
}

export async function api(path, options = {}) {
  const response = await fetch(path, options);
  const body = response.headers.get("content-type")?.includes("json") ? await response.json() : null;
  if (!response.ok) {
    const err = new Error(body?.message || `${response.status} ${response.statusText}`);
    err.status = response.status;
    err.body = body;
    throw err;
  }
  return body;
}

// A mutation (POST/PUT) with a JSON body or none.
export function send(method, path, body) {
  const options = { method, headers: headers(body !== undefined) };
  if (body !== undefined) options.body = JSON.stringify(body);
  return api(path, options);
}

// The field-by-field reasons of a 422, or the message of any other error.
export function describe(err) {
  const fields = err.body?.detail;
  return Array.isArray(fields) ? fields.map((d) => `${d.field}: ${d.reason}`).join("\n") : err.message;
}

export function openStream(trialId, onMessage, onBadClose) {
  const proto = location.protocol === "https:" ? "wss" : "ws";
  const protocols = token() ? ["bearer", token()] : [];
  const ws = new WebSocket(`${proto}://${location.host}/trials/${trialId}/stream`, protocols);
  ws.onmessage = (event) => onMessage(JSON.parse(event.data));
  ws.onclose = (event) => {
    if (event.code !== 1000 && event.code !== 1005) onBadClose(event.reason || String(event.code));
  };
  return ws;
}
