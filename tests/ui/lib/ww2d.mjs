// WW2D set-up for the UI tests: the scripted teacher's demonstrations of a
// verb (verbd simulate --teacher --demonstration) on the authors' teacher
// scenarios, or, when the data is absent, on scenarios made by `verbd
// scenarios generate`.
import { execFileSync } from "node:child_process";
import { existsSync, readFileSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { sharedData, call } from "./harness.mjs";

// The teacher-format YAML of `verb`: the authors' file, else 12 generated
// scenarios written into `dir`.
export function scenariosFile(verb, dir) {
  const shared = sharedData ? join(sharedData, "teacher", "ww2d", `${verb}.yaml`) : "";
  if (shared && existsSync(shared)) return shared;
  const out = join(dir, `${verb}.yaml`);
  execFileSync(process.env.VERBD_BIN, ["scenarios", "generate", "--verb", verb, "--count", "12", "--seed", "1", "--out", out]);
  return out;
}

// A small go set in the teacher's format, written here (no data needed):
// person at (10 m, 10 m) facing +x, the place at each of `places` ([x, y] in
// the files' units of 0.2 m), each scenario with `forward` forward actions.
export function smallGoYaml(places, forward = 2) {
  const actions = Array(forward).fill("person 1000").join(", ");
  return places.map(([x, y]) => `---
start:
  - name: person
    className: agent
    attributes: {x: 50, y: 50, heading: 0, vx: 0, vy: 0, vtheta: 0, shape-type: circle, radius: 0.25}
  - name: place
    className: obstacle
    attributes: {x: ${x}, y: ${y}, heading: 0, vx: 0, vy: 0, vtheta: 0, shape-type: circle, radius: 0.5}
actions: [${actions}]
`).join("");
}

// The authors' go scenarios when the data is there, else `fallback`; as text
// and as a file in `dir` (for a file picker).
export function goScenarios(dir, fallback) {
  const shared = sharedData ? join(sharedData, "teacher", "ww2d", "go.yaml") : "";
  const text = shared && existsSync(shared) ? readFileSync(shared, "utf8") : fallback;
  const file = join(dir, "go.yaml");
  writeFileSync(file, text);
  return { file, text, count: (text.match(/^---/gm) ?? []).length };
}

export function scenarioCount(file) {
  return readFileSync(file, "utf8").split(/^---\s*$/m).filter((doc) => /\S/.test(doc)).length;
}

// The teacher's demonstration of scenario `index` as a POST body (tracks trace).
export function teacherDemonstration(file, index) {
  const out = execFileSync(process.env.VERBD_BIN,
    ["simulate", "--scenarios", file, "--index", String(index), "--teacher", "--demonstration"], { encoding: "utf8" });
  return JSON.parse(out);
}

// Creates `verb` (roles agent, place) and uploads the teacher's
// demonstrations of `indices`, the last one waiting for the models.
export async function teach(base, verb, file, indices, { key } = {}) {
  await call(base, "POST", "/v1/verbs", { name: verb, roles: ["agent", "place"] }, { key });
  const ids = [];
  for (const [k, i] of indices.entries()) {
    const wait = k === indices.length - 1 ? "?wait=30s" : "";
    const d = await call(base, "POST", `/v1/verbs/${verb}/demonstrations${wait}`, teacherDemonstration(file, i), { key });
    ids.push(d.id);
  }
  return ids;
}

// Uploads the YAML as a scenario set; its id.
export async function uploadScenarios(base, verb, file, { key } = {}) {
  const yaml = readFileSync(file, "utf8");
  const set = await call(base, "POST", `/v1/scenarios?verb=${verb}&name=${verb}-teacher`, yaml, { type: "application/yaml", key });
  return set.id;
}
