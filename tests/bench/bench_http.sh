#!/usr/bin/env bash
# HTTP benchmark of `verbd serve` with wrk (a scene anyone can rerun):
#   1. classify: a ww3d episode against 6 verbs (the six ww3d classes
#      imported), keep-alive, 2 wrk threads × 16 and × 4 connections;
#   2. upload throughput: unlabelled and success-labelled ww3d episodes
#      (a success upload is acknowledged before the trainer builds its model);
#   3. idle RSS after start-up with the models loaded, and after the load.
# Usage: tests/bench/bench_http.sh [BUILD_DIR] [DATA_DIR] [SECONDS]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-build}"
data="${2:-$here/../../../shared/data}/kerr/ww3d"
secs="${3:-10}"
verbd="$build/server/verbd"
[ -x "$verbd" ] || { echo "bench_http: $verbd not built" >&2; exit 1; }
[ -d "$data" ] || { echo "bench_http: no ww3d data at $data" >&2; exit 1; }
command -v wrk >/dev/null || { echo "bench_http: wrk missing (deploy/install-deps.sh installs it)" >&2; exit 1; }

work="$(mktemp -d)"
pid=""
cleanup() { [ -n "$pid" ] && kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT

"$verbd" serve --listen 127.0.0.1:0 --db "$work/verbd.db" --log-level warn --http-threads 16 \
  >"$work/out" 2>"$work/err" &
pid=$!
for _ in $(seq 100); do grep -q listening "$work/out" 2>/dev/null && break; sleep 0.05; done
url="$(grep -o 'http://[0-9.:]*' "$work/out")"
echo "verbd $url (pid $pid)"

rss() { awk '/VmRSS/ {printf "%.1f MiB", $2/1024}' "/proc/$pid/status"; }
echo "idle RSS, empty database: $(rss)"

for f in "$data"/*.lisp; do
  v="$(basename "$f" .lisp)"
  curl -sf "$url/v1/verbs" --json "{\"name\":\"$v\",\"roles\":[\"agent\"]}" >/dev/null
  curl -sf "$url/v1/verbs/$v:import?binding=agent:wubble" -H 'Content-Type: text/plain' --data-binary "@$f" >/dev/null
done
echo "verbs: $(curl -sf "$url/v1/verbs" | python3 -c 'import json,sys; print(", ".join(v["name"] for v in json.load(sys.stdin)["verbs"]))')"

# The query: the first approach episode, with the binding (lifted like the models).
curl -sf "$url/v1/demonstrations/1" | python3 -c '
import json, sys
d = json.load(sys.stdin)
print(json.dumps({"trace": d["trace"], "binding": {"agent": "wubble"}}))' >"$work/classify.json"
echo "query: $(python3 -c 'import json,sys; t=json.load(open(sys.argv[1]))["trace"]; print(len(t["fluents"]), "fluents,", t["length"], "steps")' "$work/classify.json"), \
$(curl -sf "$url/v1/classify" --json @"$work/classify.json" | python3 -c 'import json,sys; r=json.load(sys.stdin); print(r["sequence_length"], "tokens; best:", r["ranking"][0]["verb"])')"
curl -sf "$url/v1/classify" --json @"$work/classify.json" >/dev/null  # warm the model snapshot
sleep 1.5  # the daemon returns freed heap pages once a second
echo "idle RSS, 6 verbs with models loaded: $(rss)"

cat >"$work/post.lua" <<'LUA'
local f = io.open(os.getenv("BODY"), "rb"); local body = f:read("*a"); f:close()
wrk.method = "POST"; wrk.body = body; wrk.headers["Content-Type"] = "application/json"
local bad = 0
response = function(status) if status >= 300 then bad = bad + 1 end end
done = function(summary, latency, requests)
  io.write(string.format("non-2xx: %d\n", bad))
end
LUA

for conns in 16 4; do
  echo; echo "== classify (signature), $secs s, 2 threads, $conns connections"
  BODY="$work/classify.json" wrk -t2 -c"$conns" -d"${secs}s" --latency -s "$work/post.lua" "$url/v1/classify"
done

# Upload bodies: the same episode, unlabelled and labelled success.
python3 - "$work" <<'PY'
import json, sys
w = sys.argv[1]
q = json.load(open(w + "/classify.json"))
json.dump({"source": "robot", "binding": {"agent": "wubble"}, "trace": q["trace"]}, open(w + "/upload.json", "w"))
json.dump({"source": "robot", "label": "success", "binding": {"agent": "wubble"}, "trace": q["trace"]}, open(w + "/success.json", "w"))
PY
up="$(stat -c %s "$work/upload.json")"
echo; echo "== upload, unlabelled ($up bytes each), $secs s, 2 threads, 4 connections"
BODY="$work/upload.json" wrk -t2 -c4 -d"${secs}s" --latency -s "$work/post.lua" "$url/v1/verbs/approach/demonstrations"
echo; echo "== upload, labelled success (the trainer builds the models meanwhile), $secs s, 1 thread, 2 connections"
BODY="$work/success.json" wrk -t1 -c2 -d"${secs}s" --latency -s "$work/post.lua" "$url/v1/verbs/push/demonstrations"
sleep 2
echo; echo "RSS after the load: $(rss)"
curl -sf "$url/metrics" | grep -E '^verbd_(demonstrations|verbs|resident)'
