#!/usr/bin/env python3
"""How the PostgreSQL job queue's statements cost as the executions table grows (issue #20).

Every job ever run stays a row of `executions`; the queue's statements run often (a claim per
worker thread every 250 ms when idle, a lease renewal per process every 2 s, a count per submit, an
event trim every 16 job ends of a process), so none may cost in proportion to the rows.

Rules fixed before any figure:
- A throwaway cluster (tests/support/pg_cluster.sh), one database migrated by `verbd serve` (the
  schema the daemon runs on), one verb.
- For N in --rows: the table is grown to N finished (succeeded) jobs, finished one second apart, plus
  5 queued jobs; 1 000 of the finished jobs (the oldest) hold one event each, as if not trimmed yet;
  then ANALYZE.
- Each statement below is the one storage/pg_executions.cpp runs (copied here: keep them equal; the
  trim with the default --kept-execution-logs, 1 000), run under EXPLAIN ANALYZE inside a transaction
  that is rolled back (the table stays as grown), 7 times;
  the median execution time is reported, with the plan's top node.
Standard library only; psql from the cluster's bin folder.

    python3 tests/bench/queue_growth.py --verbd build/server/verbd [--rows 1000,10000,100000,300000] [--json]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import scale_out  # noqa: E402
import workers_throughput as wt  # noqa: E402

NOW_MS = "(extract(epoch from clock_timestamp()) * 1000)::bigint"
FINISHED = "('succeeded', 'failed', 'cancelled')"
STATEMENTS = {
    "claim": "SELECT id FROM executions WHERE status IN ('queued', 'interrupted') "
             f"OR (status = 'running' AND (lease_until IS NULL OR lease_until < {NOW_MS})) "
             "ORDER BY id LIMIT 1 FOR UPDATE SKIP LOCKED",
    "renew": f"UPDATE executions SET lease_until = {NOW_MS} + 10000 "
             "WHERE worker = 'w' AND status = 'running' RETURNING id, cancel_requested",
    "count waiting": "SELECT count(*) FROM executions WHERE status IN ('queued', 'interrupted')",
    "trim events": "WITH cutoff AS (SELECT finished_at, id FROM executions "
                   f"WHERE status IN {FINISHED} ORDER BY finished_at DESC, id DESC OFFSET 1000 LIMIT 1) "
                   "DELETE FROM execution_events ev USING executions e, cutoff "
                   f"WHERE e.id = ev.execution_id AND e.status IN {FINISHED} "
                   "AND (e.finished_at, e.id) <= (cutoff.finished_at, cutoff.id)",
    # The trim as schema 3 ran it, for comparison: it sorts every finished job.
    "trim, schema 3": "DELETE FROM execution_events WHERE execution_id IN (SELECT id FROM executions "
                      f"WHERE status IN {FINISHED} ORDER BY finished_at DESC, id DESC OFFSET 1000)",
}


def psql(bindir, db, sql):
    r = subprocess.run([os.path.join(bindir, "psql"), db, "-X", "-q", "-At", "-v", "ON_ERROR_STOP=1", "-c", sql],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit("psql: " + r.stderr.strip())
    return r.stdout.strip()


def timed(bindir, db, sql, repeats=7):
    times, node = [], ""
    for _ in range(repeats):
        out = psql(bindir, db, f"BEGIN; EXPLAIN (ANALYZE, FORMAT JSON) {sql}; ROLLBACK")
        plan = json.loads(out)[0]
        times.append(plan["Execution Time"])
        node = plan["Plan"]["Node Type"]
        p = plan["Plan"]
        while p.get("Plans") and not p.get("Index Name") and p["Node Type"] not in ("Seq Scan",):
            p = p["Plans"][0]
        node = p["Node Type"] + (" " + p["Index Name"] if p.get("Index Name") else "")
    return statistics.median(times), node


def grow(bindir, db, verb_id, have, want):
    if want <= have:
        return
    psql(bindir, db,
         "INSERT INTO executions(verb_id, scenario_id, scenario_index, request, status, result, created_at, "
         "started_at, finished_at) SELECT {v}, 1, 0, '{{}}', 'succeeded', '{{}}', 'x', 'x', "
         "to_char(timestamp '2026-01-01' + (g || ' seconds')::interval, 'YYYY-MM-DD\"T\"HH24:MI:SS\"Z\"') "
         "FROM generate_series({a}, {b}) g".format(v=verb_id, a=have + 1, b=want))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--verbd", required=True)
    ap.add_argument("--rows", default="1000,10000,100000,300000")
    ap.add_argument("--json", action="store_true")
    opts = ap.parse_args()
    rows = [int(x) for x in opts.rows.split(",")]
    bindir = subprocess.run([os.path.join(HERE, "..", "support", "pg_cluster.sh"), "bindir"], check=True,
                            capture_output=True, text=True).stdout.strip()
    cluster = scale_out.Cluster()
    out = []
    try:
        db = wt.fresh_database(cluster.uri, "queue")
        p, port = scale_out.serve(opts, db)  # migrates
        try:
            assert wt.call(f"http://127.0.0.1:{port}", "POST", "/v1/verbs",
                           {"name": "go", "roles": ["agent", "place"]})[0] == 201
        finally:
            p.terminate()
            p.wait()
        verb_id = int(psql(bindir, db, "SELECT id FROM verbs"))
        # The rows point at scenario 1, which need not exist for these statements.
        psql(bindir, db, "ALTER TABLE executions DROP CONSTRAINT IF EXISTS executions_scenario_id_fkey")
        have = 0
        for n in rows:
            grow(bindir, db, verb_id, have, n)
            have = max(have, n)
            psql(bindir, db, "DELETE FROM executions WHERE status = 'queued'; DELETE FROM execution_events")
            psql(bindir, db,
                 "INSERT INTO executions(verb_id, scenario_id, scenario_index, request, status, created_at) "
                 f"SELECT {verb_id}, 1, 0, '{{}}', 'queued', 'x' FROM generate_series(1, 5)")
            psql(bindir, db,
                 "INSERT INTO execution_events(execution_id, id, event, data) SELECT id, 1, 'succeeded', '{}' "
                 "FROM executions WHERE status = 'succeeded' ORDER BY id LIMIT 1000")
            psql(bindir, db, "ANALYZE")
            row = {"rows": n}
            for name, sql in STATEMENTS.items():
                ms, node = timed(bindir, db, sql)
                row[name] = {"ms": round(ms, 3), "plan": node}
            out.append(row)
            print(json.dumps(row), file=sys.stderr, flush=True)
    finally:
        cluster.stop()
    if opts.json:
        print(json.dumps(out, indent=1))
        return
    names = list(STATEMENTS)
    print("| finished jobs | " + " | ".join(names) + " |")
    print("| --- " * (len(names) + 1) + "|")
    for r in out:
        print(f"| {r['rows']:,} | " + " | ".join(f"{r[k]['ms']:.3f} ms ({r[k]['plan']})" for k in names) + " |")


if __name__ == "__main__":
    main()
