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
  std::vector<SettingRank> ranks;  // every setting any set has, in first-seen order
  auto index_of = [&](const std::string& setting) {
    for (std::size_t i = 0; i < ranks.size(); ++i) {
      if (ranks[i].setting == setting) return i;
    }
    ranks.push_back({setting, 0, 0, 0, 0});
    return ranks.size() - 1;
  };
  std::vector<const PoolCell*> voting;
  for (const auto& c : cells) {
    if (c.method != method || c.sweep.empty()) continue;
    voting.push_back(&c);
    for (const auto& s : c.sweep) index_of(s.setting);
  }
  std::vector<double> accuracy_sum(ranks.size(), 0);
  for (const PoolCell* c : voting) {
    std::vector<bool> present(ranks.size(), false);
    const auto n_present = static_cast<double>(c->sweep.size());
    for (const auto& s : c->sweep) {
      // Rank = 1 + number strictly better + half the others tied with it.
      double better = 0, tied = 0;
      for (const auto& o : c->sweep) {
        if (&o == &s) continue;
        if (o.accuracy > s.accuracy) ++better;
        if (o.accuracy == s.accuracy) ++tied;
      }
      const std::size_t i = index_of(s.setting);
      present[i] = true;
      ranks[i].mean_rank += 1 + better + tied / 2;
      accuracy_sum[i] += s.accuracy;
      ++ranks[i].sets;
    }
    // Settings that did not finish on this set share its last ranks.
    const auto n_all = static_cast<double>(ranks.size());
    for (std::size_t i = 0; i < ranks.size(); ++i) {
      if (present[i]) continue;
      ranks[i].mean_rank += (n_present + 1 + n_all) / 2;
      ++ranks[i].unfinished;
    }
  }
  for (std::size_t i = 0; i < ranks.size(); ++i) {
    const auto voted = static_cast<double>(voting.size());
    if (voted > 0) ranks[i].mean_rank /= voted;
    if (ranks[i].sets > 0) ranks[i].mean_accuracy = accuracy_sum[i] / ranks[i].sets;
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
    if (c.finished && !c.why.empty()) out << "  (" << c.why << ")";
    out << "\n";
  }
  for (const auto& method : methods_of(cells)) {
    const auto ranks = mean_ranks(cells, method);
    if (ranks.empty()) continue;
    std::string run;
    for (const auto& c : cells) {
      if (c.method == method) run = c.setting;
    }
    out << "\n" << method << " settings by mean rank over the "
        << ranks.front().sets + ranks.front().unfinished
        << " sets with a sweep (1 = most accurate on a set; a setting that did not finish on a "
           "set ranks last there):\n";
    for (const auto& r : ranks) {
      out << "  " << std::left << std::setw(56) << r.setting << std::right << std::setprecision(2)
          << std::setw(6) << r.mean_rank << "   mean accuracy " << 100 * r.mean_accuracy << " %";
      if (r.unfinished > 0) out << " where it finished (not on " << r.unfinished << ")";
      out << (r.setting == run ? "   (the setting run)" : "") << "\n";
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
    }
    if (!c.why.empty()) row["why"] = c.why;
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
                      {"mean_accuracy", r.mean_accuracy}, {"sets", r.sets},
                      {"unfinished", r.unfinished}});
    }
    if (!list.empty()) ranks[method] = std::move(list);
  }
  return {{"format", "verbd.classify-pool/1"}, {"cells", std::move(rows)}, {"ranks", std::move(ranks)}};
}

}  // namespace verbd
