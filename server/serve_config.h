// ServeConfig: every setting of `verbd serve`, with its flag, environment
// twin and default in one place (add_serve_options registers them on CLI11,
// which shows defaults and env names in --help). Plain value.
#pragma once

#include <CLI/CLI.hpp>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>

#include "server/edge_limits.h"
#include "api/limits.h"
#include "api/streams.h"
#include "server/jobs/executions.h"
#include "server/jobs/trainer.h"
#include "storage/open_store.h"

namespace verbd::server {

struct ServeConfig {
  std::string listen = "127.0.0.1:8080";  // host:port; port 0 picks a free one
  std::string db = "./verbd.db";  // a SQLite file, or a postgresql:// URI (storage/open_store.h)
  int db_pool_size = storage::StoreOptions{}.pool_size;  // PostgreSQL connections at most
  // Connections served at once besides event streams, one thread each; past them 503. The default
  // follows a rule (docs/results.md#hardening): all threads held by slow clients (the worst, ~123 KiB
  // each with a full header block, tests/bench/connection_cost.py) take at most 1/16 of the default
  // --memory-budget, rounded down to a power of two.
  int http_threads = 512;
  int workers = 1;         // simulator threads of execution jobs (CPU-bound: one per core to spare)
  int execution_queue = 16;  // queued execution jobs at most; past it POST .../executions answers 429
  // A claimed job's lease and its renewal (server/jobs/executions.h): a process killed with jobs
  // leaves them to other workers after lease_seconds at most.
  double lease_seconds = 10;
  double lease_renew_seconds = 2;
  int max_attempts = 10;   // a job's attempts at most (ExecutionOptions::max_attempts)
  std::string api_keys;    // key file; empty: no authentication
  std::string log_level = "info";
  std::size_t max_body_bytes = std::size_t{16} << 20;
  int keep_alive_seconds = 1;  // short, so that SIGTERM is quick
  int read_timeout_seconds = 10;
  double drain_seconds = 0;    // after SIGTERM, answer /readyz 503 this long before closing
  int busy_timeout_ms = 5000;
  double stream_idle_seconds = 600;  // live-recognition streams expire after this long idle
  int max_event_connections = 4;     // open SSE connections; each holds a thread of its own, on top of http_threads
  // Request line, headers and body must arrive within this. The default follows a rule
  // (docs/results.md#hardening): a default-size body (16 MiB) on a 5 Mbit/s uplink takes 26.8 s,
  // rounded up to a multiple of 10 s.
  double request_timeout_seconds = 30;
  std::size_t max_header_bytes = std::size_t{64} << 10;  // request line + headers; past it 431
  int max_header_count = 100;                           // header lines; past it 431
  bool allow_unauthenticated = false;  // listen beyond loopback without --api-keys
  double idempotency_ttl_seconds = 86400;  // an Idempotency-Key is remembered this long
  int max_event_connections_per_client = 0;  // 0: half of max_event_connections, at least 1
  int max_streams = 1000;                    // live-recognition streams open at once
  int max_streams_per_client = 0;            // 0: half of max_streams, at least 1
  api::WorkLimits work_limits;       // work one request may cause (api/limits.h)
  std::size_t memory_budget_bytes = std::size_t{1} << 30;  // in-flight request memory, all requests
  std::size_t max_stream_recognizers = api::StreamOptions{}.max_recognizers;
  std::size_t max_total_recognizers = api::StreamOptions{}.max_total_recognizers;
  std::size_t max_stream_memory = api::StreamOptions{}.max_total_recognizer_bytes;
  std::size_t kept_execution_logs = jobs::ExecutionOptions{}.kept_logs;
  std::size_t kept_execution_log_bytes = jobs::ExecutionOptions{}.kept_log_bytes;
  double max_training_wait_seconds = 30;  // longest ?wait= a write may ask for
  int max_training_waiters = 64;          // requests waiting for the trainer at once; past it they answer pending
  double training_retry_seconds = 1;      // after a failed build, before the trainer retries it
  std::size_t max_write_batch = storage::StoreOptions{}.max_batch;  // writes one transaction commits at most
  // MiB the trainer's per-verb states may hold between builds (server/jobs/trainer.h). The default
  // follows a rule: a quarter of the default --memory-budget (1 GiB), so the trainer's warm state and
  // the in-flight requests together stay within 1.25 GiB.
  std::size_t max_trainer_memory_mb = jobs::TrainerOptions{}.max_memory_bytes >> 20;
};

void add_serve_options(CLI::App& cmd, ServeConfig& config);
// The work-limit and memory-budget flags (called by add_serve_options).
void add_work_limit_options(CLI::App& cmd, ServeConfig& config);

// The trainer's options from the settings (--training-retry-seconds,
// --max-trainer-memory-mb), for `verbd serve` and any other process that
// trains on the same database (`verbd worker`): construct its jobs::Trainer
// with them (on_error left for the caller's log) and start() it.
jobs::TrainerOptions trainer_options(const ServeConfig& config);

// The store's training check (storage::StoreOptions::training_check) from
// the work limits: a stored demonstration over the upload route's limits
// trains no model. Every process that trains on a database (`serve`,
// `worker`) takes it from the same flags, so that a verb's models do not
// depend on which process built them.
std::function<std::optional<std::string>(const RelationalTrace&)> stored_trace_check(const api::WorkLimits& limits);

// Splits "host:port"; false (with a message) when malformed.
bool split_listen(const std::string& listen, std::string* host, int* port, std::string* error);

// The transport's limits (server/http_server.h) from the settings: its
// threads are http_threads plus max_event_connections, so event streams at
// their limit leave http_threads for requests.
EdgeLimits edge_limits(const ServeConfig& config);
// True for a host that only this machine can reach: 127.0.0.0/8, ::1 (and
// ::ffff:127.x), "localhost". Anything else (0.0.0.0, ::, a name) may be
// reachable from outside.
bool is_loopback_host(const std::string& host);

// The per-client share of `total` slots: `per_client` when given (> 0),
// else half of them, at least 1; never more than `total`.
int client_share(int per_client, int total);

}  // namespace verbd::server
