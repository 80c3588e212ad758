#include "core/teach/recognize_eval.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <nlohmann/json.hpp>

#include "core/qual/random.h"
#include "core/recognize/contact_rule.h"
#include "core/recognize/recognizer.h"
#include "core/sim/validators.h"

namespace verbd {

RecognitionCase prepare_recognition_case(const Demonstration& d, const std::string& verb, SymbolTable& symbols) {
  RecognitionCase c;
  const auto binding = sim::bind_roles(d.scenario, verb);
  if (!binding) return c;
  c.bindable = true;
  auto v = sim::validate(verb, d.trace, symbols, *binding);
  c.gold = v && v->label == Label::kSuccess;
  c.lifted = lift_trace(d.trace, *binding, symbols);
  return c;
}

RecognitionScore score_recognition(const Vfsm& machine, const std::vector<Pmts>& training,
                                   const std::vector<const RecognitionCase*>& test, const std::string& verb,
                                   const std::vector<std::string>& forbid_relations, const SymbolTable& symbols) {
  // The contact rule (core/recognize/contact_rule.h) over the verb's roles,
  // allowing what the training traces held.
  const sim::VerbInfo* info = sim::find_verb(verb);
  ContactRule rule(forbid_relations, info ? info->roles : std::vector<std::string>{});
  for (const Pmts& t : training) rule.allow_trace(t, symbols);
  std::int32_t tp = 0, fp = 0, fn = 0;
  for (const RecognitionCase* t : test) {
    bool predicted = t->bindable && !recognize(t->lifted, machine, nullptr).occurrences.empty();
    if (predicted && rule.first_break(t->lifted, symbols)) predicted = false;
    tp += predicted && t->gold;
    fp += predicted && !t->gold;
    fn += !predicted && t->gold;
  }
  RecognitionScore s;
  s.precision = tp + fp > 0 ? static_cast<double>(tp) / (tp + fp) : (fn == 0 ? 1.0 : 0.0);
  s.recall = tp + fn > 0 ? static_cast<double>(tp) / (tp + fn) : 1.0;
  s.f1 = s.precision + s.recall > 0 ? 2 * s.precision * s.recall / (s.precision + s.recall) : 0.0;
  return s;
}

Result<RecognizeEvalReport> recognize_eval(const DemonstrationSet& demos, const SymbolTable& base,
                                           const RecognizeEvalOptions& o) {
  auto it = demos.by_verb.find(o.verb);
  if (it == demos.by_verb.end()) return Error{"no demonstrations of '" + o.verb + "'", "verb"};
  const auto& own = it->second;
  if (own.size() < 2) return Error{"needs at least 2 demonstrations of '" + o.verb + "'", "verb"};
  std::vector<const Demonstration*> others;
  for (const auto& [verb, list] : demos.by_verb) {
    if (verb == o.verb) continue;
    for (const auto& d : list) others.push_back(&d);
  }
  if (o.trajectories < 1) return Error{"must be at least 1", "trajectories"};
  SymbolTable symbols = base;  // lifting interns role-named propositions

  std::vector<RecognitionCase> own_p, other_p;
  for (const auto& d : own) own_p.push_back(prepare_recognition_case(d, o.verb, symbols));
  for (const auto* d : others) other_p.push_back(prepare_recognition_case(*d, o.verb, symbols));

  const std::size_t K = own.size() - 1;
  std::vector<std::vector<double>> prec(K), rec(K), f1(K);
  for (std::int32_t r = 0; r < o.trajectories; ++r) {
    Rng rng(o.seed * 1000003u + static_cast<std::uint64_t>(r));
    std::vector<std::size_t> order(own.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    rng.shuffle(order);
    std::vector<Pmts> training;
    for (std::size_t k = 1; k <= K; ++k) {
      training.push_back(own_p[order[k - 1]].lifted);
      const Vfsm machine = learn_vfsm(o.model, training, symbols, o.fraction);
      std::vector<const RecognitionCase*> test{&own_p[order[k]]};
      std::vector<std::size_t> pick(other_p.size());
      for (std::size_t i = 0; i < pick.size(); ++i) pick[i] = i;
      rng.shuffle(pick);
      for (std::size_t i = 0; i < pick.size() && i < static_cast<std::size_t>(o.negatives); ++i) {
        test.push_back(&other_p[pick[i]]);
      }
      const RecognitionScore score =
          score_recognition(machine, training, test, o.verb, o.forbid_relations, symbols);
      prec[k - 1].push_back(score.precision);
      rec[k - 1].push_back(score.recall);
      f1[k - 1].push_back(score.f1);
    }
  }
  RecognizeEvalReport out;
  out.verb = o.verb;
  out.model = std::string(vfsm_kind_name(o.model));
  out.trajectories = o.trajectories;
  out.demonstrations = static_cast<std::int32_t>(own.size());
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  for (std::size_t k = 0; k < K; ++k) {
    RecognitionPoint pt;
    pt.k = static_cast<std::int32_t>(k + 1);
    pt.precision = mean(prec[k]);
    pt.recall = mean(rec[k]);
    pt.f1 = mean(f1[k]);
    double var = 0;
    for (double x : f1[k]) var += (x - pt.f1) * (x - pt.f1);
    const auto n = static_cast<double>(f1[k].size());
    pt.f1_se = n > 1 ? std::sqrt(var / (n - 1) / n) : 0.0;
    out.per_k.push_back(pt);
  }
  return out;
}

nlohmann::json to_json(const RecognizeEvalReport& r) {
  nlohmann::json per_k = nlohmann::json::array();
  for (const auto& p : r.per_k) {
    per_k.push_back({{"k", p.k}, {"precision", p.precision}, {"recall", p.recall}, {"f1", p.f1},
                     {"f1_se", p.f1_se}});
  }
  return {{"verb", r.verb},
          {"model", r.model},
          {"trajectories", r.trajectories},
          {"demonstrations", r.demonstrations},
          {"per_k", std::move(per_k)}};
}

}  // namespace verbd
