#include <sys/resource.h>

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/qual/lisp_reader.h"
#include "core/teach/classify_cv.h"
#include "core/teach/classify_pool.h"
#include "core/teach/reference_figures.h"
#include "core/teach/synthetic.h"
#include "server/child_run.h"
#include "server/commands.h"

namespace verbd::cli {

namespace {

struct ClassifyCvArgs {
  std::string data;
  CvOptions cv;
  std::string methods = "signature,knn";
  std::string signature_distance{signature_distance_name(CvOptions{}.signature.distance)};
  std::string knn_vote{knn_vote_name(CvOptions{}.knn.vote)};
  std::string sets;            // pool: the sets to run (comma-separated; empty = all)
  double time_limit = 600;     // pool: seconds per set and method (0 = none)
  bool json = false;
};

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const auto comma = s.find(',', start);
    const auto part = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!part.empty()) out.push_back(part);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

// The data set named by --data: a generated one or a folder of .lisp files.
Result<Dataset> load_data(const std::string& data, SymbolTable& symbols) {
  if (data == "generated") return make_order_dataset(symbols, OrderDatasetOptions{});
  if (data == "generated-long") {
    LongDatasetOptions o;
    o.per_class = 20;
    return make_long_dataset(symbols, o);
  }
  if (data == "generated-pursuit") return make_pursuit_dataset(symbols, PursuitDatasetOptions{});
  return read_kerr_dir(data, symbols);
}

CvOptions cv_options(const ClassifyCvArgs& args) {
  CvOptions cv = args.cv;
  cv.knn_sequence.window = cv.sequence.window;  // --window is both methods
  cv.methods = split_commas(args.methods);
  cv.signature.distance = *parse_signature_distance(args.signature_distance);
  cv.knn.vote = *parse_knn_vote(args.knn_vote);
  return cv;
}

Result<CvReport> run_one(const std::string& data, const CvOptions& cv) {
  SymbolTable symbols;
  auto read = load_data(data, symbols);
  if (!read) return read.error();
  return classify_cv(*read, symbols, cv);
}

std::int64_t peak_rss_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<std::int64_t>(usage.ru_maxrss) * 1024;  // kilobytes on Linux
}

int run_single(const ClassifyCvArgs& args) {
  SymbolTable symbols;
  auto data = load_data(args.data, symbols);
  if (!data) {  // a data set that does not read is invalid input (exit 1), as before the pool
    std::cerr << "verbd classify-cv: " << data.error().describe() << "\n";
    return 1;
  }
  auto report = classify_cv(*data, symbols, cv_options(args));
  if (!report) {
    std::cerr << "verbd classify-cv: " << report.error().describe() << "\n";
    return 2;
  }
  if (args.json) {
    auto j = to_json(*report);
    j["peak_rss_bytes"] = peak_rss_bytes();
    std::cout << j.dump() << "\n";
  } else {
    std::cout << to_text(*report) << "\npeak memory " << peak_rss_bytes() / (1 << 20) << " MB\n";
  }
  return 0;
}

// Each set and method in a child process of its own, so that its time, peak
// memory and time limit are its own.
int run_pool(const ClassifyCvArgs& args) {
  auto listed = list_pool(args.data);
  if (!listed) {
    std::cerr << "verbd classify-cv: " << listed.error().describe() << "\n";
    return 2;
  }
  std::vector<std::string> sets = *listed;
  if (!args.sets.empty()) {
    sets = split_commas(args.sets);
    for (const auto& s : sets) {
      if (std::find(listed->begin(), listed->end(), s) == listed->end()) {
        std::cerr << "verbd classify-cv: --sets: no data set '" << s << "' in " << args.data << "\n";
        return 2;
      }
    }
  }
  const CvOptions base = cv_options(args);
  std::vector<PoolCell> cells;
  for (const auto& set : sets) {
    const std::string dir = (std::filesystem::path(args.data) / set).string();
    for (const auto& method : base.methods) {
      CvOptions cv = base;
      cv.methods = {method};
      PoolCell cell;
      cell.set = set;
      cell.method = method;
      cell.setting = cv.tune ? "tuned" : method == "knn" ? setting_name(cv.knn) : setting_name(cv.signature);
      // A signature sweep trains once per pruning setting: each in a child of
      // its own, so that one past the limit keeps the others' results.
      std::vector<std::optional<std::int32_t>> parts = {std::nullopt};
      if (cv.sweep && method == "signature") parts.assign(std::begin(kSweepPruneEvery), std::end(kSweepPruneEvery));
      for (const auto& part : parts) {
        cv.sweep_prune_every = part;
        const auto outcome = run_in_child(
            [&] {
              auto report = run_one(dir, cv);
              if (!report) return nlohmann::json{{"error", report.error().describe()}}.dump();
              return to_json(*report).dump();
            },
            args.time_limit);
        cell.seconds += outcome.seconds;
        cell.peak_rss_bytes = std::max(cell.peak_rss_bytes, outcome.peak_rss_bytes);
        std::string why = outcome.why;
        if (outcome.status == ChildOutcome::Status::kOk) {
          const auto j = nlohmann::json::parse(outcome.output);
          if (j.contains("error")) {
            why = j["error"].get<std::string>();
          } else {
            const auto& m = j["methods"][method];
            cell.finished = true;
            cell.accuracy = m["accuracy"].get<double>();
            cell.std = m["std"].get<double>();
            cell.instances = j["instances"].get<std::int32_t>();
            cell.classes = static_cast<std::int32_t>(j["classes"].size());
            cell.mean_tokens = j["mean_tokens"].get<double>();
            for (const auto& r : m.value("sweep", nlohmann::json::array())) {
              cell.sweep.push_back({r["setting"].get<std::string>(), r["accuracy"].get<double>(),
                                    r["std"].get<double>()});
            }
          }
        }
        if (!why.empty()) {
          if (!cell.why.empty()) cell.why += "; ";
          cell.why += part ? "the sweep's prune_every=" + std::to_string(*part) + " part: " + why : why;
        }
      }
      std::cerr << set << " " << method << ": ";
      if (cell.finished) {
        std::cerr << std::fixed << std::setprecision(2) << 100 * cell.accuracy << " % in "
                  << std::setprecision(1) << cell.seconds << " s, "
                  << cell.peak_rss_bytes / (1 << 20) << " MB" << (cell.why.empty() ? "" : " (" + cell.why + ")")
                  << "\n";
      } else {
        std::cerr << cell.why << "\n";
      }
      cells.push_back(std::move(cell));
    }
  }
  const auto reference = read_reference_figures(args.data);
  if (args.json) {
    std::cout << pool_json(cells, reference).dump() << "\n";
  } else {
    std::cout << pool_text(cells, reference);
  }
  bool all = true;
  for (const auto& c : cells) all = all && c.finished && c.why.empty();
  return all ? 0 : 1;
}

int run_classify_cv(const ClassifyCvArgs& args) {
  const bool pool = args.data.rfind("generated", 0) != 0 &&
                    std::filesystem::is_directory(args.data) && !holds_data_set(args.data);
  return pool ? run_pool(args) : run_single(args);
}

}  // namespace

void add_classify_cv(CLI::App& app, Runner& run) {
  auto args = std::make_shared<ClassifyCvArgs>();
  auto* cmd = app.add_subcommand(
      "classify-cv",
      "Stratified k-fold cross-validation of the signature and k-NN classifiers on a folder of "
      "Kerr fluent files (one file per class)");
  cmd->add_option("--data", args->data,
                  "Folder of .lisp files, one per class; a folder of such folders (a pool: every "
                  "set, one table); or 'generated' (classes that differ only in temporal order) or "
                  "'generated-long' (~20 000-token episodes) or 'generated-pursuit' (chase and flee, mirror "
                  "images of each other)")
      ->required();
  cmd->add_option("--folds", args->cv.folds, "Number of folds")->capture_default_str();
  cmd->add_option("--seed", args->cv.seed, "Seed of the fold shuffle")->capture_default_str();
  cmd->add_option("--window", args->cv.sequence.window,
                  "Allen window in steps: pairs with b.start - a.end >= window are unrelated (0 = "
                  "unlimited)")
      ->capture_default_str();
  cmd->add_option("--partners", args->cv.sequence.partners,
                  "Signature: relate each fluent to at most this many partners, the latest-ending "
                  "ones before it (0 = unlimited)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--knn-partners", args->cv.knn_sequence.partners,
                  "k-NN: the same cap for the k-NN's sequences (0 = unlimited)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--method", args->methods, "Comma-separated methods: signature, knn")
      ->capture_default_str();
  cmd->add_option("--threads", args->cv.threads, "Worker threads (0 = all cores)")
      ->capture_default_str();
  cmd->add_option("--test-fraction", args->cv.signature.test_fraction,
                  "Signature test-time pruning: keep tokens seen in at least this fraction of "
                  "training episodes")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_flag("--contrast", args->cv.signature.contrast,
               "Signature test-time: weigh each class's tokens by how much more often its "
               "episodes hold them than the other classes'");
  cmd->add_option("--prune-every", args->cv.signature.prune_every,
                  "Signature training: prune after every N episodes (0 = never)")
      ->capture_default_str();
  cmd->add_option("--prune-weight", args->cv.signature.prune_weight,
                  "Signature training: periodic pruning drops tokens of weight <= this")
      ->capture_default_str();
  cmd->add_option("--signature-distance", args->signature_distance,
                  "Signature distance: cosine (1 - m/(|w|·sqrt(n))) or original (1 - m/sum w)")
      ->capture_default_str()
      ->check(CLI::IsMember({"cosine", "original"}));
  cmd->add_option("--k", args->cv.knn.k, "k of the k-NN baseline")->capture_default_str();
  cmd->add_option("--knn-vote", args->knn_vote,
                  "k-NN vote weights: dudani ((d_k-d)/(d_k-d_1)) or inverse (1/d, the original)")
      ->capture_default_str()
      ->check(CLI::IsMember({"dudani", "inverse"}));
  cmd->add_flag("--sweep", args->cv.sweep,
               "Also score every setting of the fixed grids (k-NN k x vote, signature distance x "
               "test fraction) on the same folds; with a pool, rank them across the sets");
  cmd->add_flag("--tune", args->cv.tune,
               "Choose each outer fold's setting from the grids by a 5-fold inner "
               "cross-validation on that fold's training episodes (the test fold is never seen)");
  cmd->add_option("--sets", args->sets,
                  "With a folder of data sets: run only these (comma-separated folder names)");
  cmd->add_option("--time-limit", args->time_limit,
                  "With a folder of data sets: seconds per set and method before it is stopped "
                  "(0 = none)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--json", args->json, "Print one JSON object instead of a table");
  cmd->callback([args, &run] { run = [args] { return run_classify_cv(*args); }; });
}

}  // namespace verbd::cli
