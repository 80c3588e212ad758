// A verb's learning curve as SVG: one mark per teaching episode, in the
// order they were started, at the height of its planning time; the mark's
// shape and colour say the label the validator gave the robot's execution
// (success: a disc, violation: a cross, neither: a square; an episode not
// finished yet: a hollow ring on the axis). The line joins the finished
// episodes. Every mark carries a <title> for a tooltip and data-episode /
// data-label for tests.
//
//   parent.append(curve(episodes));   // episodes: GET /v1/verbs/{verb}/episodes's
import { s, seconds } from "./dom.js";

const W = 640;
const H = 220;
const M = { left: 66, right: 16, top: 14, bottom: 40 };

export function finished(e) {
  return !["queued", "running"].includes(e.status);
}

export function curve(episodes, { label = "Learning curve" } = {}) {
  const svg = s("svg", { viewBox: `0 0 ${W} ${H}`, class: "curve", role: "img", "aria-label": label });
  const plotW = W - M.left - M.right;
  const plotH = H - M.top - M.bottom;
  const n = episodes.length;
  const times = episodes.map((e) => e.planning_seconds).filter((t) => typeof t === "number");
  const top = Math.max(...times, 0.001) * 1.1;
  const x = (i) => M.left + (n <= 1 ? plotW / 2 : (i * plotW) / (n - 1));
  const y = (t) => M.top + plotH - (t / top) * plotH;

  // Axes, with the planning time at 0, half and the top.
  svg.append(s("line", { x1: M.left, y1: M.top, x2: M.left, y2: M.top + plotH, class: "curve-axis" }));
  svg.append(s("line", { x1: M.left, y1: M.top + plotH, x2: M.left + plotW, y2: M.top + plotH, class: "curve-axis" }));
  for (const f of [0, 0.5, 1]) {
    const t = top * f;
    svg.append(s("line", { x1: M.left - 4, y1: y(t), x2: M.left + plotW, y2: y(t), class: f ? "curve-grid" : "curve-axis" }));
    svg.append(s("text", { x: M.left - 6, y: y(t) + 4, class: "curve-tick", "text-anchor": "end" }, seconds(t)));
  }
  svg.append(s("text", { x: 10, y: M.top + plotH / 2, class: "curve-title",
                         transform: `rotate(-90 10 ${M.top + plotH / 2})`, "text-anchor": "middle" }, "planning time"));
  const every = Math.max(1, Math.ceil(n / 16));
  episodes.forEach((_e, i) => {
    if (i % every === 0 || i === n - 1) {
      svg.append(s("text", { x: x(i), y: M.top + plotH + 16, class: "curve-tick", "text-anchor": "middle" }, String(i + 1)));
    }
  });
  svg.append(s("text", { x: M.left + plotW / 2, y: H - 4, class: "curve-title", "text-anchor": "middle" }, "episode"));
  if (!n) return svg;

  const done = episodes.map((e, i) => [e, i]).filter(([e]) => finished(e) && typeof e.planning_seconds === "number");
  if (done.length > 1) {
    svg.append(s("polyline", { class: "curve-line", points: done.map(([e, i]) => `${x(i)},${y(e.planning_seconds)}`).join(" ") }));
  }
  episodes.forEach((e, i) => {
    const px = x(i);
    const label = finished(e) ? (e.label ?? e.status) : "pending";
    const py = finished(e) && typeof e.planning_seconds === "number" ? y(e.planning_seconds) : M.top + plotH;
    const g = s("g", { class: `curve-point ${label}`, "data-episode": i + 1, "data-label": label });
    if (label === "success") g.append(s("circle", { cx: px, cy: py, r: 6 }));
    else if (label === "violation") g.append(s("path", { d: `M${px - 5},${py - 5}L${px + 5},${py + 5}M${px - 5},${py + 5}L${px + 5},${py - 5}` }));
    else if (label === "neither") g.append(s("rect", { x: px - 5, y: py - 5, width: 10, height: 10 }));
    else g.append(s("circle", { cx: px, cy: py, r: 6 }));
    const time = typeof e.planning_seconds === "number" ? `, ${seconds(e.planning_seconds)} planning` : "";
    g.append(s("title", {}, `Episode ${i + 1} (execution ${e.id}): ${label}${time}`));
    svg.append(g);
  });
  return svg;
}
