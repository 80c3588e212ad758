#include "core/teach/learning_curve.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

namespace verbd {

namespace {

// A CSV field: quoted when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

std::string optional_number(const std::optional<double>& x) { return x ? number(*x) : ""; }

// Splits one CSV line (RFC 4180 quoting, no embedded line breaks).
std::vector<std::string> csv_split(std::string_view line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

std::optional<double> parse_double(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double standard_error(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = mean(v);
  double var = 0;
  for (double x : v) var += (x - m) * (x - m);
  const auto n = static_cast<double>(v.size());
  return std::sqrt(var / (n - 1) / n);
}

}  // namespace

std::string trajectory_csv(const std::vector<EpisodeRecord>& episodes) {
  std::string out(kTrajectoryCsvHeader);
  out += "\n";
  for (const EpisodeRecord& e : episodes) {
    out += std::to_string(e.episode) + "," + csv_field(e.scenario) + "," + label_name(e.label) + "," +
           number(e.planning_ms) + "," + optional_number(e.precision) + "," + optional_number(e.recall) + "," +
           optional_number(e.f1) + "\n";
  }
  return out;
}

Result<std::vector<EpisodeRecord>> parse_trajectory_csv(std::string_view text, const std::string& where) {
  std::vector<EpisodeRecord> out;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::string at = where + ":" + std::to_string(line_no);
    if (line_no == 1) {
      if (line != kTrajectoryCsvHeader) {
        return Error{"expected the header '" + std::string(kTrajectoryCsvHeader) + "'", at};
      }
      continue;
    }
    if (line.empty()) continue;
    const auto f = csv_split(line);
    if (f.size() != 7) return Error{"expected 7 fields, found " + std::to_string(f.size()), at};
    EpisodeRecord e;
    const auto ep = parse_double(f[0]);
    if (!ep || *ep < 0 || *ep != std::floor(*ep)) return Error{"not an episode number: '" + f[0] + "'", at + ": episode"};
    e.episode = static_cast<std::int32_t>(*ep);
    e.scenario = f[1];
    const auto label = parse_label(f[2]);
    if (!label) return Error{"not a label (success, violation, neither): '" + f[2] + "'", at + ": label"};
    e.label = *label;
    const auto ms = parse_double(f[3]);
    if (!ms || *ms < 0) return Error{"not a duration: '" + f[3] + "'", at + ": planning_ms"};
    e.planning_ms = *ms;
    const char* names[] = {"precision", "recall", "f1"};
    std::optional<double>* slots[] = {&e.precision, &e.recall, &e.f1};
    for (int k = 0; k < 3; ++k) {
      const std::string& s = f[static_cast<std::size_t>(4 + k)];
      if (s.empty()) continue;
      const auto v = parse_double(s);
      if (!v || *v < 0 || *v > 1) return Error{"not a rate in [0, 1]: '" + s + "'", at + ": " + names[k]};
      *slots[k] = *v;
    }
    if (e.episode != static_cast<std::int32_t>(out.size())) {
      return Error{"episodes must be consecutive from 0; expected " + std::to_string(out.size()), at + ": episode"};
    }
    out.push_back(std::move(e));
  }
  if (line_no == 0) return Error{"empty file", where};
  return out;
}

nlohmann::json to_json(const GeneralizationResult& g) {
  return {{"scenarios", g.scenarios},
          {"success", g.success},
          {"violation", g.violation},
          {"neither", g.neither},
          {"success_rate", g.rate()}};
}

Result<GeneralizationResult> generalization_from_json(const nlohmann::json& j) {
  if (!j.is_object()) return Error{"must be an object", "generalization"};
  GeneralizationResult g;
  const char* names[] = {"scenarios", "success", "violation", "neither"};
  std::int32_t* slots[] = {&g.scenarios, &g.success, &g.violation, &g.neither};
  for (int k = 0; k < 4; ++k) {
    const auto it = j.find(names[k]);
    if (it == j.end() || !it->is_number_integer() || it->get<std::int64_t>() < 0) {
      return Error{"must be a non-negative integer", std::string("generalization.") + names[k]};
    }
    *slots[k] = it->get<std::int32_t>();
  }
  if (g.success + g.violation + g.neither != g.scenarios) {
    return Error{"success + violation + neither must equal scenarios", "generalization"};
  }
  return g;
}

CurveSummary summarize_curve(const std::string& verb, const std::string& model,
                             const std::vector<std::vector<EpisodeRecord>>& trajectories,
                             const std::vector<GeneralizationResult>& generalization) {
  CurveSummary s;
  s.verb = verb;
  s.model = model;
  s.trajectories = static_cast<std::int32_t>(trajectories.size());
  std::size_t longest = 0, shortest = trajectories.empty() ? 0 : SIZE_MAX;
  for (const auto& t : trajectories) {
    longest = std::max(longest, t.size());
    shortest = std::min(shortest, t.size());
  }
  for (std::size_t e = 0; e < longest; ++e) {
    std::vector<double> success, f1, ms;
    for (const auto& t : trajectories) {
      if (e >= t.size()) continue;
      success.push_back(t[e].label == Label::kSuccess ? 1.0 : 0.0);
      if (t[e].f1) f1.push_back(*t[e].f1);
      ms.push_back(t[e].planning_ms);
    }
    CurvePoint p;
    p.episode = static_cast<std::int32_t>(e);
    p.n = static_cast<std::int32_t>(success.size());
    p.p_success = mean(success);
    p.p_success_se = std::sqrt(p.p_success * (1 - p.p_success) / static_cast<double>(p.n));
    if (!f1.empty()) {
      p.f1 = mean(f1);
      p.f1_se = standard_error(f1);
    }
    p.planning_ms = mean(ms);
    s.per_episode.push_back(p);
  }
  if (shortest >= 2) {
    const CurvePoint& last = s.per_episode[shortest - 1];
    s.final_p_success = last.p_success;
    s.final_f1 = last.f1;
    std::vector<double> ps, fs, ms;
    for (std::size_t e = 1; e < shortest; ++e) {
      ps.push_back(s.per_episode[e].p_success);
      ms.push_back(s.per_episode[e].planning_ms);
      if (s.per_episode[e].f1) fs.push_back(*s.per_episode[e].f1);
    }
    s.mean_p_success = mean(ps);
    if (!fs.empty()) s.mean_f1 = mean(fs);
    s.mean_planning_ms = mean(ms);
  }
  std::vector<double> rates;
  for (const auto& g : generalization) {
    if (g.scenarios == 0) continue;
    rates.push_back(g.rate());
    s.generalization_scenarios = g.scenarios;
  }
  if (!rates.empty()) {
    s.generalization_rate = mean(rates);
    s.generalization_se = standard_error(rates);
  }
  return s;
}

nlohmann::json to_json(const CurveSummary& s) {
  auto opt = [](const std::optional<double>& x) { return x ? nlohmann::json(*x) : nlohmann::json(nullptr); };
  nlohmann::json per = nlohmann::json::array();
  for (const CurvePoint& p : s.per_episode) {
    per.push_back({{"episode", p.episode},
                   {"n", p.n},
                   {"p_success", p.p_success},
                   {"p_success_se", p.p_success_se},
                   {"f1", opt(p.f1)},
                   {"f1_se", opt(p.f1_se)},
                   {"planning_ms", p.planning_ms}});
  }
  return {{"verb", s.verb},
          {"model", s.model},
          {"trajectories", s.trajectories},
          {"final_p_success", s.final_p_success},
          {"mean_p_success", s.mean_p_success},
          {"final_f1", opt(s.final_f1)},
          {"mean_f1", opt(s.mean_f1)},
          {"mean_planning_ms", s.mean_planning_ms},
          {"generalization",
           {{"scenarios_per_trajectory", s.generalization_scenarios},
            {"success_rate", opt(s.generalization_rate)},
            {"success_rate_se", opt(s.generalization_se)}}},
          {"per_episode", std::move(per)}};
}

}  // namespace verbd
