#include "server/serve_config.h"

#include <arpa/inet.h>

#include <algorithm>
#include <limits>

namespace verbd::server {

void add_serve_options(CLI::App& cmd, ServeConfig& c) {
  cmd.add_option("--listen", c.listen, "Address to listen on, host:port (port 0: any free port)")
      ->envname("VERBD_LISTEN")->capture_default_str();
  cmd.add_option("--db", c.db,
                 "The store: a SQLite database file (created when missing), or a PostgreSQL connection URI "
                 "(postgresql://user@host:port/dbname?... or postgres://...) shared by any number of processes")
      ->envname("VERBD_DB")->capture_default_str();
  cmd.add_option("--db-pool-size", c.db_pool_size,
                 "PostgreSQL only: connections of the store's pool, the most store calls that run at once")
      ->envname("VERBD_DB_POOL_SIZE")->check(CLI::Range(1, 1000))->capture_default_str();
  cmd.add_option("--http-threads", c.http_threads,
                 "Connections served at once, one thread each (event streams have --max-event-connections more); "
                 "past them a new connection is answered 503 with Retry-After and closed")
      ->envname("VERBD_HTTP_THREADS")->check(CLI::Range(1, 1024))->capture_default_str();
  cmd.add_option("--workers", c.workers,
                 "Simulator threads running execution jobs, one job each; planning is CPU-bound, so give at most "
                 "the cores the server may use. 0: none (with PostgreSQL, `verbd worker` processes run the jobs)")
      ->envname("VERBD_WORKERS")->check(CLI::Range(0, 256))->capture_default_str();
  cmd.add_option("--execution-queue", c.execution_queue,
                 "Execution jobs that may wait for a worker; past it POST /v1/verbs/{verb}/executions answers 429 "
                 "with Retry-After")
      ->envname("VERBD_EXECUTION_QUEUE")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd.add_option("--lease-seconds", c.lease_seconds,
                 "A claimed execution job's lease: a process killed with its jobs leaves them to other workers "
                 "(PostgreSQL) after this long")
      ->envname("VERBD_LEASE_SECONDS")->check(CLI::Range(1.0, 3600.0))->capture_default_str();
  cmd.add_option("--lease-renew-seconds", c.lease_renew_seconds,
                 "How often the leases of running jobs are renewed (at most half of --lease-seconds)")
      ->envname("VERBD_LEASE_RENEW_SECONDS")->check(CLI::Range(0.1, 1800.0))->capture_default_str();
  cmd.add_option("--max-attempts", c.max_attempts,
                 "A job's attempts at most: one whose earlier attempts all ended without an outcome (a killed, "
                 "crashed or stopped process, or the database failing as it ended) fails instead of running again")
      ->envname("VERBD_MAX_ATTEMPTS")->check(CLI::Range(1, 1000))->capture_default_str();
  cmd.add_option("--api-keys", c.api_keys,
                 "Key file (`read|write NAME SECRET` per line); when given, /v1 needs Authorization: Bearer")
      ->envname("VERBD_API_KEYS")->check(CLI::ExistingFile);
  cmd.add_option("--log-level", c.log_level, "debug, info, warn, error or off")
      ->envname("VERBD_LOG_LEVEL")->check(CLI::IsMember({"debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  cmd.add_option("--max-body-bytes", c.max_body_bytes,
                 "Largest request body, counted after decompression (chunked bodies too)")
      ->envname("VERBD_MAX_BODY_BYTES")->check(CLI::Range(std::size_t{1024}, std::size_t{1} << 32))
      ->capture_default_str();
  cmd.add_option("--keep-alive-seconds", c.keep_alive_seconds, "Idle keep-alive timeout")
      ->envname("VERBD_KEEP_ALIVE_SECONDS")->check(CLI::Range(1, 300))->capture_default_str();
  cmd.add_option("--read-timeout-seconds", c.read_timeout_seconds, "Timeout of each read of a request")
      ->envname("VERBD_READ_TIMEOUT_SECONDS")->check(CLI::Range(1, 3600))->capture_default_str();
  cmd.add_option("--drain-seconds", c.drain_seconds,
                 "After SIGTERM, keep serving with /readyz failing this long before closing")
      ->envname("VERBD_DRAIN_SECONDS")->check(CLI::Range(0.0, 300.0))->capture_default_str();
  cmd.add_option("--busy-timeout-ms", c.busy_timeout_ms, "How long a store call waits for the database: SQLite's busy timeout, or a free PostgreSQL connection")
      ->envname("VERBD_BUSY_TIMEOUT_MS")->check(CLI::Range(0, 600000))->capture_default_str();
  cmd.add_option("--stream-idle-seconds", c.stream_idle_seconds,
                 "Live-recognition streams with no states posted and no event connection expire after this long "
                 "(streams live in memory and do not survive a restart)")
      ->envname("VERBD_STREAM_IDLE_SECONDS")->check(CLI::Range(0.1, 86400.0))->capture_default_str();
  cmd.add_option("--max-event-connections", c.max_event_connections,
                 "Open Server-Sent-Events connections at once (each holds a thread, added to --http-threads); past "
                 "it GET .../events answers 503 with Retry-After")
      ->envname("VERBD_MAX_EVENT_CONNECTIONS")->check(CLI::Range(1, 1023))->capture_default_str();
  cmd.add_option("--request-timeout-seconds", c.request_timeout_seconds,
                 "A request's line, headers and body must all arrive within this time after its first byte; past "
                 "it the connection is closed (408 while the headers are incomplete)")
      ->envname("VERBD_REQUEST_TIMEOUT_SECONDS")->check(CLI::Range(0.1, 3600.0))->capture_default_str();
  cmd.add_option("--max-header-bytes", c.max_header_bytes,
                 "Largest request line plus headers; past it 431 and the connection is closed (request lines past "
                 "8192 bytes get 414)")
      ->envname("VERBD_MAX_HEADER_BYTES")->check(CLI::Range(std::size_t{1024}, std::size_t{1} << 24))
      ->capture_default_str();
  cmd.add_option("--max-header-count", c.max_header_count,
                 "Most header lines in one request; past it 431 and the connection is closed")
      ->envname("VERBD_MAX_HEADER_COUNT")->check(CLI::Range(8, 10000))->capture_default_str();
  cmd.add_flag("--allow-unauthenticated", c.allow_unauthenticated,
               "Allow --listen on a non-loopback address without --api-keys (only behind something that "
               "authenticates); without it such a server refuses to start")
      ->envname("VERBD_ALLOW_UNAUTHENTICATED");
  cmd.add_option("--idempotency-ttl-seconds", c.idempotency_ttl_seconds,
                 "How long an Idempotency-Key is remembered; a key reused after that is a new request (expired "
                 "keys are purged at start and as writes go on)")
      ->envname("VERBD_IDEMPOTENCY_TTL_SECONDS")->check(CLI::Range(1.0, 365.0 * 86400))->capture_default_str();
  cmd.add_option("--max-event-connections-per-client", c.max_event_connections_per_client,
                 "Event connections one API key (without keys: one remote address) may hold; 0: half of "
                 "--max-event-connections, at least 1; past it GET .../events answers 429 with Retry-After")
      ->envname("VERBD_MAX_EVENT_CONNECTIONS_PER_CLIENT")->check(CLI::Range(0, 1023))->capture_default_str();
  cmd.add_option("--max-streams", c.max_streams,
                 "Live-recognition streams open at once; past it POST /v1/streams answers 503 with Retry-After")
      ->envname("VERBD_MAX_STREAMS")->check(CLI::Range(1, 1000000))->capture_default_str();
  cmd.add_option("--max-streams-per-client", c.max_streams_per_client,
                 "Streams one API key (without keys: one remote address) may hold open; 0: half of --max-streams, "
                 "at least 1; past it POST /v1/streams answers 429 with Retry-After")
      ->envname("VERBD_MAX_STREAMS_PER_CLIENT")->check(CLI::Range(0, 1000000))->capture_default_str();
  // The trainer (server/jobs/trainer.h): writes answer before their models are built.
  cmd.add_option("--max-training-wait-seconds", c.max_training_wait_seconds,
                 "Longest ?wait= an upload, import, label or delete may ask for (the request blocks until the "
                 "models include it); past it 400")
      ->envname("VERBD_MAX_TRAINING_WAIT_SECONDS")->check(CLI::Range(0.0, 3600.0))->capture_default_str();
  cmd.add_option("--max-training-waiters", c.max_training_waiters,
                 "Requests that may wait for the trainer at once (each holds an HTTP thread); past it a ?wait= "
                 "request answers at once with training.pending true and training.wait \"refused-busy\"")
      ->envname("VERBD_MAX_TRAINING_WAITERS")->check(CLI::Range(0, 100000))->capture_default_str();
  cmd.add_option("--training-retry-seconds", c.training_retry_seconds,
                 "After a failed model build (database busy, disk full), wait this long before retrying it")
      ->envname("VERBD_TRAINING_RETRY_SECONDS")->check(CLI::Range(0.01, 3600.0))->capture_default_str();
  cmd.add_option("--max-write-batch", c.max_write_batch,
                 "Most writes committed together in one transaction (one fsync): writes arriving while the "
                 "database is busy wait and commit as one batch; 1: every write commits alone")
      ->envname("VERBD_MAX_WRITE_BATCH")->check(CLI::Range(std::size_t{1}, std::size_t{65536}))
      ->capture_default_str();
  cmd.add_option("--max-trainer-memory-mb", c.max_trainer_memory_mb,
                 "MiB (estimated) the trainer may keep between builds so that a build reads only what changed "
                 "(each verb's labelled demonstrations, lifted, and its signature); past it the least recently "
                 "built verbs are dropped and their next build reads the verb whole; 0: keep none")
      ->envname("VERBD_MAX_TRAINER_MEMORY_MB")->check(CLI::Range(std::size_t{0}, std::size_t{1} << 20))
      ->capture_default_str();
  add_work_limit_options(cmd, c);
}

bool is_loopback_host(const std::string& host) {
  if (host == "localhost") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) {
    if (IN6_IS_ADDR_LOOPBACK(&v6)) return true;
    return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
  }
  return false;
}

int client_share(int per_client, int total) {
  if (per_client > 0) return std::min(per_client, total);
  return std::max(1, total / 2);
}

void add_work_limit_options(CLI::App& cmd, ServeConfig& c) {
  // Work limits (api/limits.h): past one, the request gets 422 too-much-work naming the flag.
  auto& w = c.work_limits;
  const auto positive = CLI::Range(std::size_t{1}, std::numeric_limits<std::size_t>::max());
  cmd.add_option("--max-allen-pairs", w.max_allen_pairs,
                 "Related fluent pairs (Allen relations, tokens of the qualitative sequence) of one trace")
      ->envname("VERBD_MAX_ALLEN_PAIRS")->check(positive)->capture_default_str();
  cmd.add_option("--max-trace-cells", w.max_trace_cells,
                 "Steps plus the sum of fluent durations of one trace (its size as one state per step)")
      ->envname("VERBD_MAX_TRACE_CELLS")->check(positive)->capture_default_str();
  cmd.add_option("--max-recognition-work", w.max_recognition_work,
                 "POST /v1/recognize: (verb, binding) pairs searched times the trace's cells")
      ->envname("VERBD_MAX_RECOGNITION_WORK")->check(positive)->capture_default_str();
  cmd.add_option("--max-alignment-work", w.max_alignment_work,
                 "Match values one alignment computes: POST /v1/classify sums them over the verbs it ranks, and a "
                 "success past it against its verb's signature is left out of the signature")
      ->envname("VERBD_MAX_ALIGNMENT_WORK")->check(positive)->capture_default_str();
  cmd.add_option("--max-planning-iterations", w.max_planning_iterations,
                 "Executions and episodes: iterations per decision times planner threads")
      ->envname("VERBD_MAX_PLANNING_ITERATIONS")->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 40))
      ->capture_default_str();
  cmd.add_option("--max-scenario-nodes", w.max_scenario_nodes, "POST /v1/scenarios: YAML nodes of one body")
      ->envname("VERBD_MAX_SCENARIO_NODES")->check(positive)->capture_default_str();
  cmd.add_option("--max-stream-recognizers", c.max_stream_recognizers,
                 "(verb, binding) recognizers of one live-recognition stream (422 past it)")
      ->envname("VERBD_MAX_STREAM_RECOGNIZERS")->check(positive)->capture_default_str();
  cmd.add_option("--max-total-recognizers", c.max_total_recognizers,
                 "Recognizers of all open streams together (503 with Retry-After past it)")
      ->envname("VERBD_MAX_TOTAL_RECOGNIZERS")->check(positive)->capture_default_str();
  cmd.add_option("--max-stream-memory", c.max_stream_memory,
                 "Bytes the recognizers of all open streams hold together (each a few words per node of its verb's "
                 "machines): past it a stream's new recognizers get 503 with Retry-After, 422 when they alone need more")
      ->envname("VERBD_MAX_STREAM_MEMORY")->check(positive)->capture_default_str();
  cmd.add_option("--memory-budget", c.memory_budget_bytes,
                 "Bytes all in-flight requests may hold together, each reserving 40 x its body; past it a request "
                 "gets 503 with Retry-After (413 when it alone needs more); 0: unbounded")
      ->envname("VERBD_MEMORY_BUDGET")->capture_default_str();
  // The event logs of finished executions (server/jobs/executions.h): past either bound the oldest is evicted.
  cmd.add_option("--kept-execution-logs", c.kept_execution_logs,
                 "Finished executions whose event logs stay in memory for GET /v1/executions/{id}/events; "
                 "an evicted one answers 410")
      ->envname("VERBD_KEPT_EXECUTION_LOGS")->check(CLI::Range(std::size_t{0}, std::size_t{1} << 24))
      ->capture_default_str();
  cmd.add_option("--kept-execution-log-bytes", c.kept_execution_log_bytes,
                 "Bytes of event text those kept logs may hold together")
      ->envname("VERBD_KEPT_EXECUTION_LOG_BYTES")->check(CLI::Range(std::size_t{0}, std::size_t{1} << 40))
      ->capture_default_str();
}

jobs::TrainerOptions trainer_options(const ServeConfig& c) {
  jobs::TrainerOptions t;
  t.retry_backoff = std::chrono::milliseconds(static_cast<std::int64_t>(c.training_retry_seconds * 1000));
  t.max_memory_bytes = c.max_trainer_memory_mb << 20;
  t.max_alignment_work = c.work_limits.max_alignment_work;
  return t;
}

std::function<std::optional<std::string>(const RelationalTrace&)> stored_trace_check(const api::WorkLimits& limits) {
  return [limits](const RelationalTrace& trace) -> std::optional<std::string> {
    auto refused = api::check_trace_work(trace, limits, "trace");
    if (!refused) return std::nullopt;
    return refused->detail;
  };
}

bool split_listen(const std::string& listen, std::string* host, int* port, std::string* error) {
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == listen.size()) {
    *error = "--listen must be host:port, e.g. 127.0.0.1:8080, not '" + listen + "'";
    return false;
  }
  const std::string p = listen.substr(colon + 1);
  if (p.size() > 5 || p.find_first_not_of("0123456789") != std::string::npos || std::stoi(p) > 65535) {
    *error = "--listen port must be 0-65535, not '" + p + "'";
    return false;
  }
  *host = listen.substr(0, colon);
  if (host->size() > 2 && host->front() == '[' && host->back() == ']') *host = host->substr(1, host->size() - 2);
  *port = std::stoi(p);
  return true;
}

EdgeLimits edge_limits(const ServeConfig& c) {
  EdgeLimits e;
  e.request_timeout = std::chrono::milliseconds(static_cast<std::int64_t>(c.request_timeout_seconds * 1000));
  e.idle_timeout = std::chrono::seconds(c.keep_alive_seconds);
  e.io_timeout = std::chrono::seconds(c.read_timeout_seconds);
  e.max_header_bytes = c.max_header_bytes;
  e.max_header_count = static_cast<std::size_t>(c.max_header_count);
  e.max_body_bytes = c.max_body_bytes;
  e.max_connections = c.http_threads + c.max_event_connections;
  return e;
}

}  // namespace verbd::server
