// The pool form of the classification experiment: every data set of a folder
// of data sets (../shared/data/kerr), each method's accuracy, time and peak
// memory in one table beside the authors' figures, and — with a sweep — the
// mean rank of each grid setting across the sets, the rule the classifiers'
// defaults are chosen by (docs/classification.md). Running the sets is the
// command's job (server/classify_cv_command.cpp); this file lists them and
// summarises the results. Pure functions.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/qual/result.h"
#include "core/teach/classify_cv.h"
#include "core/teach/reference_figures.h"

namespace verbd {

// True when `dir` holds at least one .lisp file (one data set).
bool holds_data_set(const std::string& dir);

// The data sets of a pool folder: its subfolders that hold a data set, by name.
// An error when there is none.
Result<std::vector<std::string>> list_pool(const std::string& dir);

// One set × method of a pool run.
struct PoolCell {
  std::string set, method;
  std::string setting;  // setting_name() of the options the method ran with
  bool finished = false;
  std::string why;  // when not finished: what stopped it
  double accuracy = 0, std = 0;
  double seconds = 0;               // wall time of the method (the child's, with reading the set)
  std::int64_t peak_rss_bytes = 0;  // of the process that ran it
  std::int32_t instances = 0, classes = 0;
  double mean_tokens = 0;
  std::vector<SettingReport> sweep;
};

// One grid setting's standing across the sets with a sweep: its rank on each
// set (1 = most accurate; tied settings share the mean of their ranks; the
// settings that did not finish on a set share its last ranks), averaged.
struct SettingRank {
  std::string setting;
  double mean_rank = 0;
  double mean_accuracy = 0;     // over the sets where it finished
  std::int32_t sets = 0;        // where it finished
  std::int32_t unfinished = 0;  // sets with a sweep where it did not
};

// The settings of `method`'s sweeps ranked, best mean rank first (ties in
// first-seen order). A set where none of the method's settings finished
// does not vote.
std::vector<SettingRank> mean_ranks(const std::vector<PoolCell>& cells, const std::string& method);

std::string pool_text(const std::vector<PoolCell>& cells,
                      const std::map<std::string, ReferenceFigure>& reference);
nlohmann::json pool_json(const std::vector<PoolCell>& cells,
                         const std::map<std::string, ReferenceFigure>& reference);

}  // namespace verbd
