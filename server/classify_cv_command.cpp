#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/qual/lisp_reader.h"
#include "core/teach/classify_cv.h"
#include "core/teach/synthetic.h"
#include "server/commands.h"

namespace verbd::cli {

namespace {

struct ClassifyCvArgs {
  std::string data;
  CvOptions cv;
  std::string methods = "signature,knn";
  std::string signature_distance = "cosine";
  std::string knn_vote = "dudani";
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

int run_classify_cv(const ClassifyCvArgs& args) {
  SymbolTable symbols;
  Dataset data;
  if (args.data == "generated") {
    data = make_order_dataset(symbols, OrderDatasetOptions{});
  } else if (args.data == "generated-long") {
    LongDatasetOptions o;
    o.per_class = 20;
    data = make_long_dataset(symbols, o);
  } else {
    auto read = read_kerr_dir(args.data, symbols);
    if (!read) {
      std::cerr << "verbd classify-cv: " << read.error().describe() << "\n";
      return 1;
    }
    data = std::move(read).value();
  }
  CvOptions cv = args.cv;
  cv.methods = split_commas(args.methods);
  cv.signature.distance = *parse_signature_distance(args.signature_distance);
  cv.knn.vote = *parse_knn_vote(args.knn_vote);
  auto report = classify_cv(data, symbols, cv);
  if (!report) {
    std::cerr << "verbd classify-cv: " << report.error().describe() << "\n";
    return 2;
  }
  if (args.json) {
    std::cout << to_json(*report).dump() << "\n";
  } else {
    std::cout << to_text(*report);
  }
  return 0;
}

}  // namespace

void add_classify_cv(CLI::App& app, Runner& run) {
  auto args = std::make_shared<ClassifyCvArgs>();
  auto* cmd = app.add_subcommand(
      "classify-cv",
      "Stratified k-fold cross-validation of the signature and k-NN classifiers on a folder of "
      "Kerr fluent files (one file per class)");
  cmd->add_option("--data", args->data,
                  "Folder of .lisp files, one per class; or 'generated' (classes that differ only "
                  "in temporal order) or 'generated-long' (~20 000-token episodes)")
      ->required();
  cmd->add_option("--folds", args->cv.folds, "Number of folds")->capture_default_str();
  cmd->add_option("--seed", args->cv.seed, "Seed of the fold shuffle")->capture_default_str();
  cmd->add_option("--window", args->cv.sequence.window,
                  "Allen window in steps: pairs with b.start - a.end >= window are unrelated (0 = "
                  "unlimited)")
      ->capture_default_str();
  cmd->add_option("--partners", args->cv.sequence.partners,
                  "Relate each fluent to at most this many partners, the latest-ending ones "
                  "before it (0 = unlimited)")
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
  cmd->add_flag("--json", args->json, "Print one JSON object instead of a table");
  cmd->callback([args, &run] { run = [args] { return run_classify_cv(*args); }; });
}

}  // namespace verbd::cli
