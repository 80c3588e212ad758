// The daemon serves what the experiments measure: on generated scenarios,
// each verb is learned in the daemon from teacher demonstrations (uploaded
// with their bindings) and in-process with recognize-eval's recipe
// (learn_vfsm, recognize, the contact rule); then held-out traces go through
// POST /v1/recognize with the scenario's binding and through the core
// functions directly. The occurrences must agree exactly, and so must which
// traces the contact rule rejects. The same states pushed into a live stream
// give the same acceptances, each judged on the states up to it.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/recognize/contact_rule.h"
#include "core/recognize/recognizer.h"
#include "core/sim/scenario.h"
#include "core/teach/demonstrations.h"
#include "core/teach/recognize_eval.h"
#include "shared_daemon.h"

namespace verbd::testing {
namespace {

constexpr std::size_t kPerVerb = 8;   // generated demonstrations of each verb
constexpr std::size_t kTraining = 5;  // the first ones train; the rest are held out

json states_json(const Pmts& trace, const SymbolTable& symbols) {
  json states = json::array();
  for (const State& s : trace) {
    json st = json::array();
    for (PropId p : s.props()) st.push_back(symbols.name(p));
    states.push_back(std::move(st));
  }
  return states;
}

// The grounded trace as fluents over its own steps (not collapsed), so that
// the daemon sees exactly the steps the core recognizer sees.
json fluents_json(const Pmts& trace, const SymbolTable& symbols) {
  json fl = json::array();
  for (const auto& f : fluents_from_pmts(trace)) fl.push_back({{"p", symbols.name(f.prop)}, {"start", f.start}, {"end", f.end}});
  return {{"fluents", std::move(fl)}, {"length", trace.size()}};
}

json binding_json(const RoleBinding& b) {
  json j = json::object();
  for (const auto& [role, object] : b) j[role] = object;
  return j;
}

std::vector<Occurrence> occurrences_of(const json& list) {
  std::vector<Occurrence> out;
  for (const auto& o : list) out.push_back({o["start"].get<std::int64_t>(), o["end"].get<std::int64_t>()});
  return out;
}

class RecognizeParityTest : public SharedDaemonTest<RecognizeParityTest> {
 protected:
  static void SetUpTestSuite() { ASSERT_TRUE(start_daemon("recognize-parity")); }
};

TEST_F(RecognizeParityTest, DaemonAndRecognizeEvalAgreeOnHeldOutTraces) {
  SymbolTable symbols;
  auto demos = teacher_demonstrations("generated", kExperimentVerbs, symbols, kPerVerb, /*seed=*/7);
  ASSERT_TRUE(demos.ok()) << demos.error().describe();
  auto c = daemon_->client();

  struct Learned {
    Vfsm machine;
    ContactRule rule;
  };
  std::map<std::string, Learned> learned;
  std::vector<const Demonstration*> held_out;
  for (const auto& verb : kExperimentVerbs) {
    const auto& list = demos->by_verb.at(verb);
    ASSERT_GT(list.size(), kTraining) << verb;
    const sim::VerbInfo* info = sim::find_verb(verb);
    ASSERT_NE(info, nullptr);
    ASSERT_EQ(post(*c, "/v1/verbs", {{"name", verb}, {"roles", info->roles}}).status, 201);
    std::vector<Pmts> training;
    for (std::size_t i = 0; i < list.size(); ++i) {
      if (i >= kTraining) {
        held_out.push_back(&list[i]);
        continue;
      }
      const auto binding = sim::bind_roles(list[i].scenario, verb);
      ASSERT_TRUE(binding.has_value());
      auto d = post(*c, waiting("/v1/verbs/" + verb + "/demonstrations"),
                    {{"label", "success"}, {"binding", binding_json(*binding)},
                     {"trace", {{"states", states_json(list[i].trace, symbols)}}}});
      ASSERT_EQ(d.status, 201) << d.body.dump();
      training.push_back(lift_trace(list[i].trace, *binding, symbols));
    }
    // recognize-eval's recognizer for this verb.
    Learned l{learn_vfsm(VfsmKind::kSignature, training, symbols), ContactRule(kContactRelations, info->roles)};
    for (const Pmts& t : training) l.rule.allow_trace(t, symbols);
    // The daemon learned the same machine.
    auto m = get(*c, "/v1/verbs/" + verb + "/model?kind=vfsm");
    ASSERT_EQ(m.status, 200) << m.body.dump();
    EXPECT_EQ(m.body["positive"]["machine"], l.machine.to_json(symbols)) << verb;
    learned.emplace(verb, std::move(l));
  }

  int compared = 0, recognized = 0, rejected = 0, rejected_live = 0;
  for (const Demonstration* d : held_out) {
    for (const auto& verb : kExperimentVerbs) {
      const RecognitionCase rc = prepare_recognition_case(*d, verb, symbols);
      if (!rc.bindable) continue;  // recognize-eval: a negative, never predicted
      const Learned& l = learned.at(verb);
      const auto core = recognize(rc.lifted, l.machine, nullptr).occurrences;
      const bool broken = !core.empty() && l.rule.first_break(rc.lifted, symbols).has_value();

      const auto binding = sim::bind_roles(d->scenario, verb);
      auto r = post(*c, "/v1/recognize",
                    {{"trace", fluents_json(d->trace, symbols)}, {"verbs", {verb}}, {"binding", binding_json(*binding)}});
      ASSERT_EQ(r.status, 200) << r.body.dump();
      const std::string what = d->verb + " demonstration as " + verb + ": " + r.body.dump();
      EXPECT_TRUE(r.body["violations"].empty()) << what;  // no violation was uploaded
      if (broken) {
        EXPECT_TRUE(r.body["occurrences"].empty()) << what;
        EXPECT_EQ(occurrences_of(r.body["rejected"]), core) << what;
        for (const auto& x : r.body["rejected"]) {
          EXPECT_EQ(x["contact"].get<std::string>().rfind("Collision(", 0), 0u) << what;
        }
      } else {
        EXPECT_EQ(occurrences_of(r.body["occurrences"]), core) << what;
        EXPECT_TRUE(r.body["rejected"].empty()) << what;
      }
      // A live stream of the same states: each acceptance is judged on the
      // states up to it (a stream cannot see the rest).
      auto st = post(*c, "/v1/streams", {{"verbs", {verb}}, {"binding", binding_json(*binding)}});
      ASSERT_EQ(st.status, 201) << st.body.dump();
      const std::string id = st.body["id"].get<std::string>();
      auto pushed = post(*c, "/v1/streams/" + id + "/states", {{"states", states_json(d->trace, symbols)}});
      ASSERT_EQ(pushed.status, 200) << pushed.body.dump();
      std::vector<Occurrence> live_accepted, live_rejected, want_accepted, want_rejected;
      for (const auto& e : pushed.body["events"]) {
        const Occurrence o{e.value("start", std::int64_t{-1}), e["step"].get<std::int64_t>()};
        if (e["event"] == "accepted") live_accepted.push_back(o);
        if (e["event"] == "rejected") live_rejected.push_back(o);
      }
      for (const Occurrence& o : core) {
        const Pmts prefix(rc.lifted.begin(), rc.lifted.begin() + o.end + 1);
        (l.rule.first_break(prefix, symbols) ? want_rejected : want_accepted).push_back(o);
      }
      EXPECT_EQ(live_accepted, want_accepted) << what << "\nlive: " << pushed.body.dump();
      EXPECT_EQ(live_rejected, want_rejected) << what << "\nlive: " << pushed.body.dump();
      EXPECT_EQ(del(*c, "/v1/streams/" + id).status, 204);

      ++compared;
      recognized += !core.empty() && !broken;
      rejected += broken;
      rejected_live += static_cast<int>(want_rejected.size());
    }
  }
  // Not vacuous: traces were compared, some recognized and some rejected by the rule.
  EXPECT_GT(compared, 50);
  EXPECT_GT(recognized, 0);
  EXPECT_GT(rejected, 0);
  std::printf("compared %d (trace, verb) pairs: %d recognized, %d rejected by the contact rule (%d acceptances "
              "rejected live)\n", compared, recognized, rejected, rejected_live);
}

}  // namespace
}  // namespace verbd::testing
