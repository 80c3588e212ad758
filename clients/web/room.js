// The 2-D room (Wubble World: 25 × 25 m, walls at 0 and 25) drawn as SVG:
// agents as circles with a heading line, places and waypoints (non-agents)
// as rings, each named; an optional trail per agent. Used by the player,
// live executions and scenario previews.
//
//   const room = new Room(objects, { width: 400 });   // objects: [{name, className, radius?}]
//   parent.append(room.svg);
//   room.show(poses, trails);   // poses: [{name, x, y, heading?}]; trails: {name: [{x, y}, …]}
//   room.zoom(box);             // only the square around {x0, y0, x1, y1}; room.zoom(): the whole room
import { s } from "./dom.js";

export const ROOM_SIZE = 25;

const COLORS = ["#2b6cb0", "#c05621", "#2f855a", "#6b46c1", "#b83280", "#2c7a7b"];

export class Room {
  constructor(objects, { width = 480, label = "The room" } = {}) {
    this.objects = objects.map((o, i) => ({
      ...o,
      radius: o.radius ?? (o.className === "agent" ? 0.25 : 0.5),
      color: COLORS[i % COLORS.length],
    }));
    // y grows upwards in the world, downwards in SVG: one flip for all.
    this.svg = s("svg", { viewBox: `-0.5 -0.5 ${ROOM_SIZE + 1} ${ROOM_SIZE + 1}`, width, height: width,
                          role: "img", "aria-label": label, class: "room" });
    this.svg.append(s("rect", { x: 0, y: 0, width: ROOM_SIZE, height: ROOM_SIZE, class: "room-floor" }));
    this.world = s("g", { transform: `translate(0 ${ROOM_SIZE}) scale(1 -1)` });
    this.trails = s("g", {});
    this.bodies = s("g", {});
    this.labels = s("g", {});
    this.world.append(this.trails, this.bodies);
    this.svg.append(this.world, this.labels);
    this.shapes = new Map();
    for (const o of this.objects) {
      const g = s("g", { class: o.className === "agent" ? "room-agent" : "room-place", "data-name": o.name });
      const body = s("circle", { r: o.radius, cx: 0, cy: 0, stroke: o.color,
                                 fill: o.className === "agent" ? o.color : "none" });
      g.append(body);
      if (o.className === "agent") g.append(s("line", { x1: 0, y1: 0, x2: o.radius * 2.2, y2: 0, stroke: o.color }));
      const text = s("text", { class: "room-label" }, o.name);
      this.bodies.append(g);
      this.labels.append(text);
      const trail = s("polyline", { points: "", stroke: o.color, class: "room-trail" });
      this.trails.append(trail);
      this.shapes.set(o.name, { g, text, trail, o });
    }
  }

  // Shows the square around `box` ({x0, y0, x1, y1} in metres) with a
  // margin, at least `min` metres wide; without a box the whole room. Labels
  // keep their size on screen.
  zoom(box = null, { margin = 1, min = 4 } = {}) {
    let x = -0.5, y = -0.5, size = ROOM_SIZE + 1;
    if (box) {
      size = Math.min(Math.max(box.x1 - box.x0, box.y1 - box.y0, 0) + 2 * margin, ROOM_SIZE + 1);
      size = Math.max(size, min);
      x = (box.x0 + box.x1) / 2 - size / 2;
      y = ROOM_SIZE - (box.y0 + box.y1) / 2 - size / 2;  // the world's y is flipped
    }
    this.svg.setAttribute("viewBox", `${x} ${y} ${size} ${size}`);
    const font = (0.7 * size) / (ROOM_SIZE + 1);
    for (const { text } of this.shapes.values()) text.style.fontSize = `${font}px`;
  }

  // Places every object at its pose; draws each agent's trail when given.
  show(poses, trails = {}) {
    for (const p of poses) {
      const shape = this.shapes.get(p.name);
      if (!shape) continue;
      const deg = ((p.heading ?? 0) * 180) / Math.PI;
      shape.g.setAttribute("transform", `translate(${p.x} ${p.y}) rotate(${deg})`);
      shape.text.setAttribute("x", String(p.x + shape.o.radius + 0.15));
      shape.text.setAttribute("y", String(ROOM_SIZE - p.y + 0.3));
      const t = trails[p.name];
      shape.trail.setAttribute("points", t ? t.map((q) => `${q.x},${q.y}`).join(" ") : "");
    }
  }
}

// A scenario's starting layout ({objects: [{name, className, x, y, heading?, radius?}]}) as a small room;
// with `zoom`, only the square around its objects (at least 6 m wide).
export function preview(scenario, { width = 160, zoom = false } = {}) {
  const room = new Room(scenario.objects, { width, label: `Layout: ${scenario.objects.map((o) => o.name).join(", ")}` });
  room.show(scenario.objects);
  if (zoom) room.zoom(boxOf(scenario.objects), { margin: 2, min: 6 });
  return room.svg;
}

// The box around every pose of `poses` (an iterable of {x, y}), grown by
// each object's radius (default 0.5 m); null when there is none.
export function boxOf(poses, radius = 0.5) {
  let box = null;
  for (const p of poses) {
    const r = p.radius ?? radius;
    if (!box) box = { x0: p.x - r, y0: p.y - r, x1: p.x + r, y1: p.y + r };
    box.x0 = Math.min(box.x0, p.x - r);
    box.y0 = Math.min(box.y0, p.y - r);
    box.x1 = Math.max(box.x1, p.x + r);
    box.y1 = Math.max(box.y1, p.y + r);
  }
  return box;
}
