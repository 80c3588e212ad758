// verbd: learns verb meanings from demonstrations; classifies, recognizes and
// executes them. This file opts the process into its tuning and wires the
// subcommands.
#include <CLI/CLI.hpp>
#include <iostream>

#include "server/commands.h"
#include "server/process_tuning.h"

int main(int argc, char** argv) {
  // Before any thread or library starts: see process_tuning.h for what this
  // changes process-wide (gettimeofday, malloc) and why.
  verbd::tune_process();
  CLI::App app{"verbd — learn, classify, recognize and execute verbs from demonstrations"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "verbd 0.1.0");
  verbd::cli::Runner run;
  verbd::cli::add_classify_cv(app, run);
  verbd::cli::add_recognize_eval(app, run);
  verbd::cli::add_execute_eval(app, run);
  verbd::cli::add_teach_experiment(app, run);
  verbd::cli::add_learn_execute(app, run);
  verbd::cli::add_simulate(app, run);
  verbd::cli::add_scenarios(app, run);
  verbd::cli::add_serve(app, run);
  verbd::cli::add_worker(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return run ? run() : 0;
}
