#!/usr/bin/env bash
# Uploads a demonstration as NDJSON (for large traces): a header line, then
# one state per line. --data-binary keeps the newlines.
#   clients/curl/upload-ndjson.sh VERB [URL]
set -euo pipefail
verb="${1:?usage: upload-ndjson.sh VERB [URL]}"
url="${2:-${VERBD_URL:-http://127.0.0.1:8080}}"
auth=()
[ -n "${VERBD_KEY:-}" ] && auth=(-H "Authorization: Bearer $VERBD_KEY")
printf '%s\n' \
  '{"source": "teacher", "label": "success", "binding": {"agent": "wubble"}, "format": "states"}' \
  '["InFrontOf(wubble,box1)"]' \
  '["InFrontOf(wubble,box1)", "Towards(wubble,box1)"]' \
  '["Collision(wubble,box1)"]' |
  curl -sS "${auth[@]}" "$url/v1/verbs/$verb/demonstrations" \
    -H 'Content-Type: application/x-ndjson' --data-binary @-
echo
