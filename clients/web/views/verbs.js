// The verbs: name, roles, demonstrations, each linking to its page.
import { h, replace } from "../dom.js";
import { get } from "../api.js";

export async function render(root, _params, ctx) {
  replace(root, h("h1", {}, "Verbs"));
  const verbs = [];
  let token = null;
  do {
    const q = token ? `?page_size=500&page_token=${encodeURIComponent(token)}` : "?page_size=500";
    const page = await get(`/v1/verbs${q}`, { signal: ctx.signal });
    verbs.push(...page.verbs);
    token = page.next_page_token;
  } while (token);
  if (!verbs.length) {
    root.append(h("p", { class: "muted" }, "No verbs yet. Create one with POST /v1/verbs (see the README)."));
    return;
  }
  const rows = verbs.map((v) =>
    h("tr", {},
      h("td", {}, h("a", { href: `#/verbs/${encodeURIComponent(v.name)}` }, v.name)),
      h("td", {}, v.roles.join(", ")),
      h("td", {}, String(v.demonstrations ?? 0))));
  root.append(h("div", { class: "table-wrap" },
    h("table", { "aria-label": "Verbs" },
      h("thead", {}, h("tr", {}, h("th", {}, "Verb"), h("th", {}, "Roles"), h("th", {}, "Demonstrations"))),
      h("tbody", {}, rows))));
}
