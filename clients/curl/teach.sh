#!/usr/bin/env bash
# One learning trajectory of the paper's teaching protocol against a running
# verbd, over HTTP only (issue #7 §2c):
#   clients/curl/teach.sh VERB SCENARIOS.yaml [URL]
# For each scenario of the file, in a seeded random order: the robot
# performs VERB with the model learned so far (POST …/episodes, the first
# time with an empty model), the server's validator labels the robot's
# trace (PUT …/label?auto=true: success → positive example, violation →
# negative, neither → not used), and the teacher posts its own
# demonstration of the scenario (the scripted teacher, from
# `verbd simulate --teacher --demonstration`). The label and the upload ask
# the server to answer once the verb's models include them (?wait=), so the
# next episode plans with them (an episode also waits for them itself). At
# the end it prints the episodes as the server lists them (GET
# /v1/verbs/VERB/episodes).
#
# VERB is a WW2D verb (go, go_via, follow, intercept, avoid, meet); the verb
# is created when the server has none of that name. URL defaults to
# $VERBD_URL or http://127.0.0.1:8080. Environment:
#   VERBD_KEY    a write API key (when the server runs with --api-keys)
#   VERBD_BIN    the verbd binary for the teacher's demonstrations
#                (default: verbd on PATH, else build/server/verbd)
#   SEED         the scenario order and the planner's seed (default 1)
#   ITERATIONS   UCT simulations per decision (default 500)
#   PLANNER      uct (default) or ml
#   EPISODES     stop after this many episodes (default: every scenario)
# Needs curl and jq. Bodies go with --json / --data-binary, never -d.
set -euo pipefail
die() { echo "teach.sh: $*" >&2; exit 2; }
[ $# -ge 2 ] || die "usage: teach.sh VERB SCENARIOS.yaml [URL]"
verb="$1"
file="$2"
url="${3:-${VERBD_URL:-http://127.0.0.1:8080}}"
seed="${SEED:-1}"
iterations="${ITERATIONS:-500}"
planner="${PLANNER:-uct}"
command -v jq >/dev/null || die "needs jq (apt-get install jq)"
[ -r "$file" ] || die "cannot read $file"
case "$verb" in
  go) roles='["agent","place"]' ;;
  go_via) roles='["agent","waypoint","place"]' ;;
  follow) roles='["agent","leader","place"]' ;;
  intercept | avoid) roles='["agent","enemy","place"]' ;;
  meet) roles='["agent","other","place"]' ;;
  *) die "'$verb' is not a WW2D verb (go, go_via, follow, intercept, avoid, meet): the server has no validator for it" ;;
esac
here="$(cd "$(dirname "$0")" && pwd)"
bin="${VERBD_BIN:-$(command -v verbd || echo "$here/../../build/server/verbd")}"
[ -x "$bin" ] || die "no verbd binary at $bin: set VERBD_BIN (it writes the teacher's demonstrations)"
auth=()
[ -n "${VERBD_KEY:-}" ] && auth=(-H "Authorization: Bearer $VERBD_KEY")

# call METHOD PATH [curl args…]: prints the body; fails with the problem's detail on an error status.
call() {
  local method="$1" path="$2" out status
  shift 2
  out="$(curl -sS "${auth[@]}" -X "$method" -w '\n%{http_code}' "$url$path" "$@")" || die "$method $path: no answer from $url"
  status="${out##*$'\n'}"
  out="${out%$'\n'*}"
  if [ "$status" -ge 400 ]; then
    echo "teach.sh: $method $path: $status $(jq -r '.detail // .' <<<"$out" 2>/dev/null || echo "$out")" >&2
    return 1
  fi
  printf '%s\n' "$out"
}

# The verb (kept when it exists) and the scenario set.
if ! curl -s -f "${auth[@]}" -o /dev/null "$url/v1/verbs/$verb"; then
  call POST /v1/verbs --json "{\"name\": \"$verb\", \"roles\": $roles}" >/dev/null
fi
set_json="$(call POST "/v1/scenarios?verb=$verb" -H 'Content-Type: application/yaml' --data-binary "@$file")"
set_id="$(jq -r .id <<<"$set_json")"
count="$(jq -r .count <<<"$set_json")"
echo "scenario set $set_id: $count scenarios of $file"

# A seeded order of the scenario indices.
order="$(seq 0 $((count - 1)) | awk -v s="$seed" 'BEGIN { srand(s) } { print rand() "\t" $0 }' | sort -n | cut -f2)"
limit="${EPISODES:-$count}"
k=0
for index in $order; do
  [ "$k" -lt "$limit" ] || break
  k=$((k + 1))
  # (1) The robot performs the verb with its current model.
  job="$(call POST "/v1/verbs/$verb/episodes" --json \
    "{\"scenario\": $set_id, \"index\": $index, \"planner\": \"$planner\", \"iterations\": $iterations, \"seed\": $seed}")"
  id="$(jq -r .id <<<"$job")"
  while :; do
    ep="$(call GET "/v1/executions/$id")"
    status="$(jq -r .status <<<"$ep")"
    case "$status" in queued | running) sleep 0.5 ;; *) break ;; esac
  done
  if [ "$status" != succeeded ]; then
    echo "episode $k: scenario $index: the robot's execution $id $status: $(jq -r '.error // ""' <<<"$ep")" >&2
    exit 1
  fi
  # (2) The validator labels the robot's trace, now a robot demonstration.
  demo="$(jq -r .demonstration <<<"$ep")"
  label="$(call PUT "/v1/demonstrations/$demo/label?auto=true&wait=30s" | jq -r .label)"
  # (3) The teacher's own demonstration of the same scenario.
  teacher="$("$bin" simulate --scenarios "$file" --index "$index" --teacher --verb "$verb" --demonstration \
    --scenario-ref "scenarios/$set_id#$index")"
  if [ "$(jq -r .label <<<"$teacher")" = success ]; then
    teacher_id="$(call POST "/v1/verbs/$verb/demonstrations?wait=30s" --json @- <<<"$teacher" | jq -r .id)"
    taught="teacher demonstration $teacher_id"
  else
    taught="the teacher's demonstration is not a success here: not posted"
  fi
  printf 'episode %2d  scenario %2d  robot: %-9s (%s s planning)  %s\n' "$k" "$index" "$label" \
    "$(jq -r '.planning_seconds | . * 100 | round / 100' <<<"$ep")" "$taught"
done

# The learning curve as the server keeps it.
call GET "/v1/verbs/$verb/episodes?page_size=500" |
  jq -r '.episodes as $e | "episodes: \($e | length), robot successes: \([$e[] | select(.label == "success")] | length)",
         ($e | to_entries[] | "  \(.key + 1)\t\(.value.label)\texecution \(.value.id)\tdemonstration \(.value.demonstration.id) (\(.value.demonstration.label))")'
