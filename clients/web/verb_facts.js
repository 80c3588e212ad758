// A verb's facts as the verb view (GET /v1/verbs, /v1/verbs/{verb}) gives
// them, written the same way on the verbs list and on a verb's page: its
// demonstrations by label, its models' versions, its training state.
import { h } from "./dom.js";

export const LABELS = ["success", "violation", "neither", "unlabelled"];

// "7: 3 success · 1 violation · 1 neither · 2 unlabelled" (the labels it has).
export function labelCounts(v) {
  const labels = v.labels ?? {};
  const parts = LABELS.filter((l) => labels[l]).map((l) => h("span", { class: `count ${l}` }, `${labels[l]} ${l}`));
  const out = h("span", { class: "label-counts" }, h("strong", {}, String(v.demonstrations ?? 0)));
  if (parts.length) {
    out.append(": ");
    parts.forEach((p, i) => out.append(...(i ? [" · ", p] : [p])));
  }
  return out;
}

const KIND_NAMES = { signature: "signature", "vfsm-positive": "FSM+", "vfsm-negative": "FSM−" };

// "signature v3 · FSM+ v2 · FSM− v1", or "none".
export function modelVersions(models) {
  const known = Object.keys(KIND_NAMES);
  const kinds = Object.keys(models ?? {}).sort((a, b) => (known.indexOf(a) >>> 0) - (known.indexOf(b) >>> 0));
  if (!kinds.length) return h("span", { class: "muted" }, "none");
  return h("span", {}, kinds.map((k) => `${KIND_NAMES[k] ?? k} v${models[k]}`).join(" · "));
}

// "up to date" or "pending (trained through change 3 of 5)".
export function trainingState(t) {
  if (!t) return h("span", { class: "muted" }, "–");
  if (t.pending) {
    return h("span", { class: "training pending" }, `pending (trained through change ${t.trained_through} of ${t.changes})`);
  }
  return h("span", { class: "training current" }, "up to date");
}
