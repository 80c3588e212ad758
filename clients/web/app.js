// The shell: the key field, and a hash router that renders one view at a
// time into <main id="view">. A view is a module in views/ exporting
// render(root, params, ctx); it may return a function, called when the
// user leaves the view (to close its event streams and timers).
// ctx.signal aborts when the view is left, for fetches and events().
import { h, replace } from "./dom.js";
import { apiKey, setApiKey, ApiError } from "./api.js";

// [pattern, module, section]: ":name" matches one path segment.
const routes = [
  ["/verbs", "./views/verbs.js", "verbs"],
  ["/verbs/:verb", "./views/verb.js", "verbs"],
  ["/play/demonstration/:id", "./views/player.js", "verbs"],
  ["/play/execution/:id", "./views/player.js", "executions"],
  ["/executions", "./views/executions.js", "executions"],
  ["/scenarios", "./views/scenarios.js", "scenarios"],
];

function match(path) {
  const parts = path.split("/").filter(Boolean);
  for (const [pattern, module, section] of routes) {
    const want = pattern.split("/").filter(Boolean);
    if (want.length !== parts.length) continue;
    const params = {};
    let ok = true;
    want.forEach((w, i) => {
      if (!w.startsWith(":")) {
        if (w !== parts[i]) ok = false;
        return;
      }
      try {
        params[w.slice(1)] = decodeURIComponent(parts[i]);
      } catch (e) {
        if (!(e instanceof URIError)) throw e;
        ok = false;  // not a valid escape (#/verbs/%E0%A4): no such page
      }
    });
    if (ok) return { module, section, params, kind: pattern.split("/")[2] };
  }
  return null;
}

let leave = null;

// Shows an error of a view or a request where the user sees it.
export function showError(root, e) {
  const detail = e instanceof ApiError ? `${e.status} ${e.title}: ${e.detail}` : String(e?.message ?? e);
  const hint =
    e instanceof ApiError && e.status === 401 ? " Enter an API key above (the daemon runs with --api-keys)." : "";
  root.append(h("p", { class: "error", role: "alert" }, detail + hint));
}

async function render() {
  const view = document.getElementById("view");
  if (leave) {
    leave();
    leave = null;
  }
  const path = location.hash.replace(/^#/, "") || "/verbs";
  const found = match(path.split("?")[0]);
  for (const a of document.querySelectorAll("nav a")) {
    if (found && a.dataset.section === found.section) a.setAttribute("aria-current", "page");
    else a.removeAttribute("aria-current");
  }
  replace(view);
  if (!found) {
    view.append(h("h1", {}, "Not found"), h("p", {}, "No page ", h("code", {}, path), ". ", h("a", { href: "#/verbs" }, "Verbs")));
    return;
  }
  const controller = new AbortController();
  const query = new URLSearchParams(path.split("?")[1] ?? "");
  const ctx = { signal: controller.signal, query, kind: found.kind };
  let cleanup = null;
  leave = () => {
    controller.abort();
    if (typeof cleanup === "function") cleanup();
  };
  try {
    const mod = await import(found.module);
    cleanup = await mod.render(view, found.params, ctx);
  } catch (e) {
    if (!controller.signal.aborted) showError(view, e);
  }
}

// Sets the status line (progress of long work; errors that are not a view's).
export function status(text) {
  document.getElementById("status").textContent = text;
}

function start() {
  const form = document.getElementById("key-form");
  const input = document.getElementById("api-key");
  input.value = apiKey();
  form.addEventListener("submit", (ev) => {
    ev.preventDefault();
    setApiKey(input.value.trim());
    status(input.value.trim() ? "Using the API key for this tab." : "No API key.");
    render();
  });
  window.addEventListener("hashchange", render);
  render();
}

start();
