// The recognition timeline: what POST /v1/recognize found in a trace, as
// bars under the player's step axis — one row per verb and binding. An
// occurrence is a solid bar marked ✓, a violation a hatched bar marked ✗, an
// occurrence the contact rule rejected an outlined bar marked ⊘: told apart by
// shape and mark, not by colour alone. Every bar is a <button> (Tab, Enter):
// choosing it calls onJump(frame) with the frame its span starts on.
//
//   const tl = new Timeline(answer, { frames, frameOfStep, onJump });
//   parent.append(tl.el);
//   tl.setFrame(k);   // moves the cursor with the player
//
// `frames` is the length of the player's axis; frameOfStep(step) maps a
// recognition step (the collapsed states the daemon counts) to the first
// frame of the axis it stands for.
import { h } from "./dom.js";

const KINDS = {
  occurrence: { mark: "✓", word: "occurrence" },
  violation: { mark: "✗", word: "violation" },
  rejected: { mark: "⊘", word: "rejected by the contact rule" },
};

export function bindingText(binding) {
  return Object.entries(binding ?? {})
    .map(([role, object]) => `${role}=${object}`)
    .join(", ");
}

export class Timeline {
  constructor(answer, { frames, frameOfStep, onJump, steps }) {
    this.frames = Math.max(frames, 1);
    const spans = [];
    // [first frame, last frame] of recognition steps a..b.
    const lastStep = (steps ?? Infinity) - 1;
    const span = (a, b) => {
      const from = frameOfStep(a);
      const to = b >= lastStep ? this.frames - 1 : Math.max(from, frameOfStep(b + 1) - 1);
      return [from, to];
    };
    for (const o of answer.occurrences ?? []) spans.push({ ...o, kind: "occurrence", at: span(o.start, o.end), last: o.end });
    for (const v of answer.violations ?? []) spans.push({ ...v, kind: "violation", at: span(v.start, v.step), last: v.step });
    for (const r of answer.rejected ?? []) spans.push({ ...r, kind: "rejected", at: span(r.start, r.end), last: r.end });
    // One row per verb and binding, in verb order.
    const rows = new Map();
    for (const sp of spans) {
      const key = `${sp.verb} (${bindingText(sp.binding)})`;
      if (!rows.has(key)) rows.set(key, { verb: sp.verb, binding: sp.binding, spans: [] });
      rows.get(key).spans.push(sp);
    }
    const sorted = [...rows.entries()].sort(([a], [b]) => a.localeCompare(b));
    this.cursors = [];
    this.el = h("div", { class: "timeline" });
    if (!sorted.length) {
      this.el.append(h("p", { class: "muted" }, "No verb was recognized in this trace."));
      return;
    }
    const axis = h("div", { class: "tl-row tl-axis-row", "aria-hidden": "true" },
      h("div", { class: "tl-name" }, "step"), this.axis());
    this.el.append(axis);
    for (const [key, row] of sorted) {
      const track = h("div", { class: "tl-track" });
      const cursor = h("div", { class: "tl-cursor" });
      this.cursors.push(cursor);
      track.append(cursor);
      for (const sp of row.spans.sort((a, b) => a.at[0] - b.at[0])) {
        const k = KINDS[sp.kind];
        const [from, to] = sp.at;
        const extra = sp.kind === "rejected" ? `, contact ${sp.contact}` : "";
        const label = `${row.verb} ${k.word}, ${bindingText(row.binding)}, steps ${from}–${to}${extra}: go to step ${from}`;
        const bar = h("button", {
          type: "button", class: `tl-bar tl-${sp.kind}`, "aria-label": label, title: label,
          dataset: { kind: sp.kind, from: String(from), to: String(to), verb: row.verb },
          onclick: () => onJump(from),
        }, h("span", { "aria-hidden": "true" }, k.mark));
        bar.style.left = `${(100 * from) / this.frames}%`;
        bar.style.width = `${(100 * (to - from + 1)) / this.frames}%`;
        track.append(bar);
      }
      this.el.append(h("div", { class: "tl-row", role: "group", "aria-label": key },
        h("div", { class: "tl-name" }, h("strong", {}, row.verb), " ", h("span", { class: "muted" }, bindingText(row.binding))),
        track));
    }
    this.el.append(h("p", { class: "tl-legend muted" },
      h("span", { class: "tl-key tl-occurrence" }, KINDS.occurrence.mark), " occurrence ",
      h("span", { class: "tl-key tl-violation" }, KINDS.violation.mark), " violation ",
      h("span", { class: "tl-key tl-rejected" }, KINDS.rejected.mark), " rejected by the contact rule · a bar goes to its first step"));
  }

  // Tick marks at round step numbers.
  axis() {
    const el = h("div", { class: "tl-axis" });
    const n = this.frames;
    const raw = n / 6;
    const mag = 10 ** Math.floor(Math.log10(Math.max(raw, 1)));
    const every = [1, 2, 5, 10].map((m) => m * mag).find((x) => x >= raw) ?? 10 * mag;
    // No tick so near the end that its number would stick out.
    for (let t = 0; t < n && (t === 0 || t / n < 0.93); t += every) {
      const tick = h("span", { class: "tl-tick" }, String(t));
      tick.style.left = `${(100 * t) / n}%`;
      el.append(tick);
    }
    return el;
  }

  setFrame(frame) {
    for (const c of this.cursors) c.style.left = `${(100 * (frame + 0.5)) / this.frames}%`;
  }
}
