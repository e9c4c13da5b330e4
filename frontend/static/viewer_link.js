// The embedded viser scene, tied both ways to the dashboard's cursor: the cursor of a
// finished trial moves the scene's replay, and the scene's own slider moves the cursor.
// A WebGL scene costs the browser a frame loop, so it loads when asked (and stays on).
import { api, send } from "/static/api.js";

const SEND_EVERY_MS = 100;
const POLL_MS = 500;
const ECHO_MS = 400; // a cursor move that came from the scene is not sent back to it
const REMEMBER = "grasper-3d-view";

export class ViewerLink {
  // moveCursor(trialId, t) places the dashboard's cursor; frame is the panel with the iframe.
  constructor(frame, moveCursor) {
    this.frame = frame;
    this.moveCursor = moveCursor;
    this.url = null;
    this.trialId = null;
    this.pending = null;
    this.lastSent = 0;
    this.revision = -1;
    this.mutedUntil = 0;
    this.frame.querySelector("button.load").addEventListener("click", () => this.load());
    setInterval(() => this.poll(), POLL_MS);
  }

  setUrl(url) {
    if (!url || url === this.url) return;
    this.url = url;
    this.frame.querySelector("a").href = url;
    if (localStorage.getItem(REMEMBER) === "on") this.load();
  }

  load() {
    if (!this.url) return;
    localStorage.setItem(REMEMBER, "on");
    const iframe = this.frame.querySelector("iframe");
    iframe.hidden = false;
    if (iframe.src !== `${this.url}/`) iframe.src = this.url;
    this.frame.querySelector("button.load").hidden = true;
  }

  // The dashboard shows trial `id` (finished: replayable) or none.
  follow(id) { this.trialId = id; }

  cursor(t) {
    if (!this.url || this.trialId == null || performance.now() < this.mutedUntil) return;
    this.pending = t;
    const wait = SEND_EVERY_MS - (performance.now() - this.lastSent);
    if (this.timer) return;
    this.timer = setTimeout(() => this.flush(), Math.max(wait, 0));
  }

  async flush() {
    this.timer = null;
    if (this.pending == null || this.trialId == null) return;
    const t = this.pending;
    this.pending = null;
    this.lastSent = performance.now();
    try {
      const state = await send("PUT", "/viewer/replay", { trial_id: this.trialId, t: Math.max(t, 0) });
      this.revision = state.revision;
      this.frame.dataset.t = state.t;
    } catch (err) {
      this.frame.dataset.error = err.message;
    }
  }

  async poll() {
    if (!this.url || this.trialId == null || document.hidden) return;
    try {
      const state = await api("/viewer");
      this.frame.dataset.mode = state.mode;
      if (state.source === "viewer" && state.revision !== this.revision && state.trial_id === this.trialId) {
        this.revision = state.revision;
        this.mutedUntil = performance.now() + ECHO_MS;
        this.pending = null;
        this.moveCursor(state.trial_id, state.t);
      }
    } catch (err) {
      this.frame.dataset.error = err.message;
    }
  }
}
