#include "core/teach/classify_pool.h"

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

namespace verbd {

namespace fs = std::filesystem;

bool holds_data_set(const std::string& dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_regular_file(ec) && entry.path().extension() == ".lisp") return true;
  }
  return false;
}

Result<std::vector<std::string>> list_pool(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Error{"not a folder", dir};
  std::vector<std::string> sets;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_directory(ec) && holds_data_set(entry.path().string())) {
      sets.push_back(entry.path().filename().string());
    }
  }
  if (ec) return Error{"cannot list: " + ec.message(), dir};
  if (sets.empty()) {
    return Error{"holds no .lisp files and no subfolder that does (a data set is one .lisp file per class)",
                 dir};
  }
  std::sort(sets.begin(), sets.end());
  return sets;
}

std::vector<SettingRank> mean_ranks(const std::vector<PoolCell>& cells, const std::string& method) {
  std::vector<SettingRank> ranks;
  for (const auto& c : cells) {
    if (c.method != method || !c.finished || c.sweep.empty()) continue;
    if (ranks.empty()) {
      for (const auto& s : c.sweep) ranks.push_back({s.setting, 0, 0, 0});
    }
    for (std::size_t i = 0; i < c.sweep.size() && i < ranks.size(); ++i) {
      // Rank = 1 + number strictly better + half the others tied with it.
      double better = 0, tied = 0;
      for (std::size_t j = 0; j < c.sweep.size(); ++j) {
        if (j == i) continue;
        if (c.sweep[j].accuracy > c.sweep[i].accuracy) ++better;
        if (c.sweep[j].accuracy == c.sweep[i].accuracy) ++tied;
      }
      ranks[i].mean_rank += 1 + better + tied / 2;
      ranks[i].mean_accuracy += c.sweep[i].accuracy;
      ++ranks[i].sets;
    }
  }
  for (auto& r : ranks) {
    if (r.sets > 0) {
      r.mean_rank /= r.sets;
      r.mean_accuracy /= r.sets;
    }
  }
  std::stable_sort(ranks.begin(), ranks.end(), [](const SettingRank& a, const SettingRank& b) {
    return a.mean_rank < b.mean_rank;
  });
  return ranks;
}

namespace {

const ReferenceFigure* reference_for(const std::map<std::string, ReferenceFigure>& reference,
                                     const std::string& set) {
  const auto it = reference.find(set);
  return it == reference.end() ? nullptr : &it->second;
}

std::vector<std::string> methods_of(const std::vector<PoolCell>& cells) {
  std::vector<std::string> methods;
  for (const auto& c : cells) {
    if (std::find(methods.begin(), methods.end(), c.method) == methods.end()) methods.push_back(c.method);
  }
  return methods;
}

}  // namespace

std::string pool_text(const std::vector<PoolCell>& cells,
                      const std::map<std::string, ReferenceFigure>& reference) {
  std::ostringstream out;
  out << std::fixed;
  std::size_t width = 4;
  for (const auto& c : cells) width = std::max(width, c.set.size());
  out << std::left << std::setw(static_cast<int>(width) + 2) << "set" << std::setw(11) << "method"
      << std::right << std::setw(9) << "episodes" << std::setw(10) << "tokens" << std::setw(10)
      << "accuracy" << std::setw(8) << "sd" << std::setw(10) << "seconds" << std::setw(9)
      << "peak MB" << std::setw(9) << "authors" << "\n";
  for (const auto& c : cells) {
    out << std::left << std::setw(static_cast<int>(width) + 2) << c.set << std::setw(11) << c.method
        << std::right;
    if (c.finished) {
      out << std::setw(9) << c.instances << std::setw(10) << std::setprecision(0) << c.mean_tokens
          << std::setw(8) << std::setprecision(2) << 100 * c.accuracy << " %" << std::setw(8)
          << 100 * c.std << std::setw(10) << std::setprecision(1) << c.seconds << std::setw(9)
          << std::setprecision(0) << static_cast<double>(c.peak_rss_bytes) / (1 << 20);
    } else {
      out << "  " << c.why << " (" << std::setprecision(0)
          << static_cast<double>(c.peak_rss_bytes) / (1 << 20) << " MB at the end)";
    }
    if (const auto* r = reference_for(reference, c.set)) {
      const auto& v = c.method == "knn" ? r->knn : r->signature;
      if (v) {
        out << std::setw(7) << std::setprecision(2) << *v << " %";
      } else if (!r->note.empty()) {
        out << "  " << r->note;
      }
    }
    out << "\n";
  }
  for (const auto& method : methods_of(cells)) {
    const auto ranks = mean_ranks(cells, method);
    if (ranks.empty()) continue;
    std::string run;
    for (const auto& c : cells) {
      if (c.method == method) run = c.setting;
    }
    out << "\n" << method << " settings by mean rank over the " << ranks.front().sets
        << " sets it finished (1 = most accurate on a set):\n";
    for (const auto& r : ranks) {
      out << "  " << std::left << std::setw(36) << r.setting << std::right << std::setprecision(2)
          << std::setw(6) << r.mean_rank << "   mean accuracy " << 100 * r.mean_accuracy << " %"
          << (r.setting == run ? "   (the setting run)" : "") << "\n";
    }
  }
  return out.str();
}

nlohmann::json pool_json(const std::vector<PoolCell>& cells,
                         const std::map<std::string, ReferenceFigure>& reference) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& c : cells) {
    nlohmann::json row = {{"set", c.set},           {"method", c.method},
                          {"setting", c.setting},   {"finished", c.finished},
                          {"seconds", c.seconds},   {"peak_rss_bytes", c.peak_rss_bytes}};
    if (c.finished) {
      row["accuracy"] = c.accuracy;
      row["std"] = c.std;
      row["instances"] = c.instances;
      row["classes"] = c.classes;
      row["mean_tokens"] = c.mean_tokens;
    } else {
      row["why"] = c.why;
    }
    if (const auto* r = reference_for(reference, c.set)) {
      const auto& v = c.method == "knn" ? r->knn : r->signature;
      if (v) row["authors"] = *v / 100;
      if (!r->note.empty()) row["authors_note"] = r->note;
    }
    if (!c.sweep.empty()) {
      nlohmann::json sweep = nlohmann::json::array();
      for (const auto& s : c.sweep) sweep.push_back({{"setting", s.setting}, {"accuracy", s.accuracy}, {"std", s.std}});
      row["sweep"] = std::move(sweep);
    }
    rows.push_back(std::move(row));
  }
  nlohmann::json ranks = nlohmann::json::object();
  for (const auto& method : methods_of(cells)) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& r : mean_ranks(cells, method)) {
      list.push_back({{"setting", r.setting}, {"mean_rank", r.mean_rank},
                      {"mean_accuracy", r.mean_accuracy}, {"sets", r.sets}});
    }
    if (!list.empty()) ranks[method] = std::move(list);
  }
  return {{"format", "verbd.classify-pool/1"}, {"cells", std::move(rows)}, {"ranks", std::move(ranks)}};
}

}  // namespace verbd
