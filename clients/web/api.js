// The daemon's REST API, as the UI calls it: same origin only (the CSP's
// connect-src 'self'), the tab's API key (sessionStorage: it lives as long
// as the tab and is never written to disk or sent anywhere else) as a
// bearer token, and problem+json answers raised as ApiError.

const KEY = "verbd.api-key";

export function apiKey() {
  return sessionStorage.getItem(KEY) ?? "";
}

export function setApiKey(key) {
  if (key) sessionStorage.setItem(KEY, key);
  else sessionStorage.removeItem(KEY);
}

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.status = status;
    this.title = problem.title ?? "";
    this.type = problem.type ?? "";
    this.detail = problem.detail ?? "";
    this.field = problem.field ?? "";
    this.requestId = problem.request_id ?? "";
  }
}

function headers(extra = {}) {
  const h = { ...extra };
  const key = apiKey();
  if (key) h.Authorization = `Bearer ${key}`;
  return h;
}

async function fail(res) {
  let problem = {};
  try {
    problem = await res.json();
  } catch {
    problem = { title: res.statusText };
  }
  if (!problem.request_id) problem.request_id = res.headers.get("X-Request-ID") ?? "";
  return new ApiError(res.status, problem);
}

// One request; the parsed JSON answer (null for 204), or a throw of ApiError.
// `body` is sent as JSON unless it is a string (sent as it is, with `type`).
export async function request(method, path, { body, type, accept, signal, idempotencyKey } = {}) {
  const extra = {};
  let payload;
  if (body !== undefined) {
    payload = typeof body === "string" ? body : JSON.stringify(body);
    extra["Content-Type"] = type ?? "application/json";
  }
  if (accept) extra.Accept = accept;
  if (idempotencyKey) extra["Idempotency-Key"] = idempotencyKey;
  const res = await fetch(path, { method, headers: headers(extra), body: payload, signal });
  if (!res.ok) throw await fail(res);
  if (res.status === 204) return null;
  const ct = res.headers.get("Content-Type") ?? "";
  return ct.includes("json") ? res.json() : res.text();
}

export const get = (path, opts) => request("GET", path, opts);
export const post = (path, body, opts = {}) => request("POST", path, { ...opts, body });
export const put = (path, body, opts = {}) => request("PUT", path, { ...opts, body });
export const del = (path, opts) => request("DELETE", path, opts);

// A binary answer (an SVG of a verb's machines) as an object URL for an
// <img>: an image cannot run scripts, whatever the file holds. The caller
// revokes it (URL.revokeObjectURL) when the image goes.
export async function blobUrl(path, { signal } = {}) {
  const res = await fetch(path, { headers: headers(), signal });
  if (!res.ok) throw await fail(res);
  return URL.createObjectURL(await res.blob());
}

// The longest Retry-After a refused event connection is waited for (as the
// Python client's max_retry_wait); a longer one is raised.
const MAX_RETRY_MS = 10000;

// Retry-After (seconds, or an HTTP date) in ms; null when absent or unreadable.
function retryAfterMs(res) {
  const v = res.headers.get("Retry-After");
  if (v === null || v.trim() === "") return null;
  if (/^\d+$/.test(v.trim())) return Number(v.trim()) * 1000;
  const at = Date.parse(v);
  return Number.isNaN(at) ? null : Math.max(0, at - Date.now());
}

// Server-Sent Events read with fetch (EventSource cannot send the key):
// calls onEvent({id, event, data}) for each event (data parsed as JSON when
// it is JSON), reconnects after a dropped connection with Last-Event-ID, and
// ends when the server ends the stream or `signal` aborts. A connection
// refused 429 or 503 (the daemon's event connections are all taken) is tried
// again after its Retry-After (retryMs without one), up to MAX_RETRY_MS;
// another error answer is thrown. Resolves with the last event id seen.
export async function events(path, onEvent, { signal, lastEventId = 0, retryMs = 1000 } = {}) {
  let last = lastEventId;
  for (;;) {
    let ended = false;
    let wait = retryMs;
    let refused = null;  // a 429/503 that asked for a longer wait than MAX_RETRY_MS
    try {
      const h = headers({ Accept: "text/event-stream" });
      if (last) h["Last-Event-ID"] = String(last);
      const res = await fetch(path, { headers: h, signal });
      if (res.status === 429 || res.status === 503) {
        const told = retryAfterMs(res);
        const problem = await fail(res);
        if (told !== null && told > MAX_RETRY_MS) refused = problem;
        wait = Math.max(100, told ?? retryMs);
        throw problem;
      }
      if (!res.ok) throw await fail(res);
      const reader = res.body.pipeThrough(new TextDecoderStream()).getReader();
      let buffer = "";
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        buffer += value;
        let cut;
        while ((cut = buffer.search(/\r?\n\r?\n/)) >= 0) {
          const block = buffer.slice(0, cut);
          buffer = buffer.slice(cut).replace(/^\r?\n\r?\n/, "");
          const ev = parseEvent(block);
          if (!ev) continue;
          if (ev.id) last = Number(ev.id);
          onEvent(ev);
        }
      }
      ended = true;
    } catch (e) {
      if (signal?.aborted) return last;
      if (refused) throw refused;
      if (e instanceof ApiError && e.status < 500 && e.status !== 429) throw e;
    }
    if (ended || signal?.aborted) return last;
    await sleep(wait, signal);
  }
}

// Resolves after ms, or at once when signal aborts.
function sleep(ms, signal) {
  return new Promise((resolve) => {
    const t = setTimeout(done, ms);
    function done() {
      clearTimeout(t);
      signal?.removeEventListener("abort", done);
      resolve();
    }
    signal?.addEventListener("abort", done, { once: true });
  });
}

function parseEvent(block) {
  const ev = { id: "", event: "message", data: "" };
  const data = [];
  for (const line of block.split(/\r?\n/)) {
    if (!line || line.startsWith(":")) continue;
    const colon = line.indexOf(":");
    const field = colon < 0 ? line : line.slice(0, colon);
    const value = colon < 0 ? "" : line.slice(colon + 1).replace(/^ /, "");
    if (field === "data") data.push(value);
    else if (field === "id") ev.id = value;
    else if (field === "event") ev.event = value;
  }
  if (!data.length && !ev.id) return null;
  ev.data = data.join("\n");
  try {
    ev.data = JSON.parse(ev.data);
  } catch {
    // not JSON: kept as text
  }
  return ev;
}

// A verb name or id as one path segment.
export const seg = (x) => encodeURIComponent(String(x));
