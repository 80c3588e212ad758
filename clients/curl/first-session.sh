#!/usr/bin/env bash
# A first session with a running verbd (make run): create two verbs, import
# the authors' ww3d class files for them, classify an episode.
#   clients/curl/first-session.sh [URL] [DATA]
# URL defaults to http://127.0.0.1:8080, DATA to ../shared/data.
# Bodies go with --json / --data-binary: plain -d would send a form and strip newlines.
set -euo pipefail
url="${1:-${VERBD_URL:-http://127.0.0.1:8080}}"
data="${2:-../shared/data}/kerr/ww3d"
here="$(cd "$(dirname "$0")" && pwd)"
auth=()
[ -n "${VERBD_KEY:-}" ] && auth=(-H "Authorization: Bearer $VERBD_KEY")

for verb in approach push; do
  echo "== create $verb"
  curl -sS "${auth[@]}" "$url/v1/verbs" --json "{\"name\": \"$verb\", \"roles\": [\"agent\"]}"; echo
  echo "== import $data/$verb.lisp (every episode a success demonstration, wubble bound to agent)"
  curl -sS "${auth[@]}" "$url/v1/verbs/$verb:import?binding=agent:wubble&wait=30s" \
    -H 'Content-Type: text/plain' --data-binary "@$data/$verb.lisp"; echo
done
echo "== classify an approach episode"
curl -sS "${auth[@]}" "$url/v1/classify" --json "@$here/approach-episode.json"; echo
