// The verbd command line: each subcommand registers itself on the CLI11 app
// and runs when chosen. Subcommands print results on stdout and errors on
// stderr, and return the process exit code (0 ok, 1 failure, 2 bad usage).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace verbd::cli {

using Runner = std::function<int()>;

// Registers `verbd classify-cv`; `run` is set to its body when chosen.
void add_classify_cv(CLI::App& app, Runner& run);

// Registers `verbd recognize-eval` (recognition learning curves).
void add_recognize_eval(CLI::App& app, Runner& run);

// Registers `verbd execute-eval` (leave-one-out execution with UCT).
void add_execute_eval(CLI::App& app, Runner& run);

// Registers `verbd teach-experiment` (teaching-protocol learning curves).
void add_teach_experiment(CLI::App& app, Runner& run);

// Registers `verbd learn` and `verbd execute` (server/execute_command.cpp).
void add_learn_execute(CLI::App& app, Runner& run);

// Registers `verbd simulate` (WW2D trajectories and validator labels).
void add_simulate(CLI::App& app, Runner& run);
// Registers `verbd scenarios generate` (seeded scenarios as teacher YAML).
void add_scenarios(CLI::App& app, Runner& run);

// Registers `verbd serve`, the daemon (server/serve_command.cpp).
void add_serve(CLI::App& app, Runner& run);

// Registers `verbd worker`, execution jobs of a shared store without the
// HTTP API (server/worker_command.cpp).
void add_worker(CLI::App& app, Runner& run);

}  // namespace verbd::cli
