// The training recipe (core/learn/training.h): the daemon's stored model
// body and the experiments' machine come from the same learner.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/learn/training.h"

namespace verbd {
namespace {

std::vector<RelationalTrace> go_traces() {
  // The agent approaches, then touches the place and stays.
  return {RelationalTrace{{{"DistanceDecreased(agent,place)", 0, 2}, {"Collision(agent,place)", 2, 4}}, 4},
          RelationalTrace{{{"DistanceDecreased(agent,place)", 0, 3}, {"Collision(agent,place)", 3, 5}}, 5}};
}

TEST(Training, VfsmKindNamesRoundTrip) {
  for (VfsmKind k : {VfsmKind::kSignature, VfsmKind::kCore, VfsmKind::kPaperSignature}) {
    EXPECT_EQ(parse_vfsm_kind(vfsm_kind_name(k)), k);
  }
  EXPECT_FALSE(parse_vfsm_kind("ml").has_value());
}

TEST(Training, ModelKindNamesRoundTrip) {
  for (ModelKind k : kModelKinds) EXPECT_EQ(parse_model_kind(model_kind_name(k)), k);
  EXPECT_STREQ(model_kind_name(ModelKind::kVfsmNegative), "vfsm-negative");
  EXPECT_FALSE(parse_model_kind("vfsm").has_value());
}

TEST(Training, TheStoredBodyHoldsTheExperimentsMachine) {
  SymbolTable symbols;
  const auto traces = go_traces();
  const nlohmann::json body = train_vfsm_body(traces, symbols);
  std::vector<Pmts> pmts;
  for (const auto& t : traces) pmts.push_back(pmts_of(t, symbols));
  const Vfsm machine = learn_vfsm(VfsmKind::kSignature, pmts, symbols);
  EXPECT_EQ(body["machine"], machine.to_json(symbols));
  EXPECT_EQ(body["learner"], "sig");
  EXPECT_EQ(body["fraction"], kVfsmFraction);
  EXPECT_EQ(body["traces"], 2);
  EXPECT_GT(machine.node_count(), 1u);
}

TEST(Training, NoTraceGivesTheEmptyMachine) {
  SymbolTable symbols;
  const nlohmann::json body = train_vfsm_body({}, symbols, /*negative=*/true);
  EXPECT_EQ(body["machine"]["nodes"], 1);
  EXPECT_EQ(body["traces"], 0);
  EXPECT_EQ(body["fraction_used"], 0.0);
  EXPECT_EQ(body["note"], "");
  const TrainedVfsm t = train_vfsm(VfsmKind::kSignature, {}, symbols);
  EXPECT_EQ(t.machine.to_json(symbols), Vfsm().with_stage_stats({}).with_contact_orders({}, symbols).to_json(symbols));
}

TEST(Training, SignatureIsTrainedInOrder) {
  SymbolTable a, b;
  const auto traces = go_traces();
  Signature by_hand(default_signature_options());
  for (const auto& t : traces) by_hand.update(sequence_of(t, b));
  EXPECT_EQ(train_signature(traces, a).to_json(a), by_hand.to_json(b));
}

}  // namespace
}  // namespace verbd
