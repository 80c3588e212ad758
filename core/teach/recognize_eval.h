// The recognition experiment (issue: Verb FSMs and recognition, §3): for a
// verb V and each number k of training demonstrations, learn V's machine
// from k teacher demonstrations and test it on 20 traces — the held-out
// next demonstration of V and 19 demonstrations of other verbs — against
// gold labels from V's validator (a go_via demonstration is also a go).
//
// A learning trajectory is one seeded order of V's demonstrations; at step k
// the model has seen demonstrations 0…k−1 and is tested on demonstration k
// (the teaching protocol's recognition test) plus 19 others drawn with the
// seed. Traces whose scenario cannot bind V's roles are negatives (gold and
// prediction). A trace is recognized as V when the machine finds an
// occurrence in it under the scenario's binding and the contact rule
// (core/recognize/contact_rule.h) passes over it. Precision, recall and F1
// are computed per trajectory and step, then averaged over trajectories with
// the standard error of F1.
//
// Deterministic for a seed; thread-safe (it only reads its inputs, interning
// happens in its own table copy).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/learn/training.h"  // VfsmKind, learn_vfsm: the one training recipe
#include "core/learn/vfsm.h"
#include "core/recognize/contact_rule.h"
#include "core/teach/demonstrations.h"

namespace verbd {

// The recognition test (also one step of the teaching protocol, teaching.h):
// a trace prepared for V's test — whether the scenario binds V's roles, the
// gold label (V's validator says success; a go_via demonstration is also a
// go) and the trace lifted under that binding. Interns into `symbols`.
struct RecognitionCase {
  bool bindable = false;
  bool gold = false;
  Pmts lifted;
};
RecognitionCase prepare_recognition_case(const Demonstration& d, const std::string& verb, SymbolTable& symbols);

struct RecognitionScore {
  double precision = 0, recall = 0, f1 = 0;
};

// Scores V's machine on `test`: a case is predicted V when it is bindable,
// the machine finds an occurrence in it, and the contact rule
// (core/recognize/contact_rule.h: ContactRule over `forbid_relations` and V's
// roles, allowing what the lifted `training` traces held) passes over the
// whole case; empty `forbid_relations`: no rule. POST /v1/recognize and live
// streams apply the same rule. Precision is 1 when nothing is predicted
// and nothing is gold (0 when gold cases were missed); recall is 1 when
// nothing is gold.
RecognitionScore score_recognition(const Vfsm& machine, const std::vector<Pmts>& training,
                                   const std::vector<const RecognitionCase*>& test, const std::string& verb,
                                   const std::vector<std::string>& forbid_relations, const SymbolTable& symbols);

struct RecognizeEvalOptions {
  std::string verb;
  VfsmKind model = VfsmKind::kSignature;
  std::int32_t trajectories = 15;
  std::uint64_t seed = 1;
  std::int32_t negatives = 19;  // demonstrations of other verbs per test
  double fraction = 0.8;        // the signature learner's fraction
  // The contact rule's relations (core/recognize/contact_rule.h): reject a
  // recognized trace holding a contact over the verb's roles that no
  // training demonstration held — e.g. Collision(agent,enemy) for avoid.
  // Empty: off (the paper's recognizer).
  std::vector<std::string> forbid_relations = kContactRelations;
};

struct RecognitionPoint {
  std::int32_t k = 0;
  double precision = 0, recall = 0, f1 = 0, f1_se = 0;
};

struct RecognizeEvalReport {
  std::string verb, model;
  std::int32_t trajectories = 0;
  std::int32_t demonstrations = 0;  // of V
  std::vector<RecognitionPoint> per_k;
};

Result<RecognizeEvalReport> recognize_eval(const DemonstrationSet& demos, const SymbolTable& symbols,
                                           const RecognizeEvalOptions& options);

nlohmann::json to_json(const RecognizeEvalReport& r);

}  // namespace verbd
