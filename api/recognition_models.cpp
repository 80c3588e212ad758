#include "api/recognition_models.h"

#include <algorithm>
#include <optional>

#include <nlohmann/json.hpp>

namespace verbd::api {

std::size_t step_work(const RecognitionTarget& target) {
  std::size_t work = 0;
  for (const VerbMachines* vm : target.verbs) work = std::max(work, StreamingRecognizer::step_work(*vm->program));
  return work;
}

namespace {

// Fills `rule` with the contacts the verb's training demonstrations held:
// the propositions of each lifted trace at some step in [0, length), as
// the trace's states would hold them.
Status allow_training_contacts(storage::Store& store, const std::string& verb, ContactRule& rule) {
  auto traces = store.training_traces(verb);
  if (!traces) {
    // Deleted since the verbs were listed: the snapshot is stale already.
    if (traces.error().code == ErrorCode::kNotFound) return Status::Ok();
    return traces.error();
  }
  for (const auto& [id, trace] : *traces) {
    for (const auto& f : trace.fluents) {
      if (std::max(f.start, 0) < std::min(f.end, trace.length)) rule.allow(f.prop);
    }
  }
  return Status::Ok();
}

}  // namespace

Result<std::shared_ptr<const RecognitionSnapshot>> RecognitionModels::snapshot() {
  Error error;
  auto snap = cache_.get([&] { return store_.models_generation(); }, [&] { return build_snapshot(&error); });
  if (!snap) return error;
  return snap;
}

std::shared_ptr<const RecognitionSnapshot> RecognitionModels::build_snapshot(Error* error) {
  auto snap = std::make_shared<RecognitionSnapshot>();
  snap->generation = store_.models_generation();  // read before the models: a later write makes it stale
  auto verbs = store_.list_verbs();
  if (!verbs) {
    *error = verbs.error();
    return nullptr;
  }
  auto pos = store_.list_models(ModelKind::kVfsmPositive);
  auto neg = store_.list_models(ModelKind::kVfsmNegative);
  if (!pos || !neg) {
    *error = !pos ? pos.error() : neg.error();
    return nullptr;
  }
  auto machine_of = [&](const storage::Model& m) -> std::optional<Vfsm> {
    auto j = nlohmann::json::parse(m.body, nullptr, false);
    if (!j.is_object() || !j.contains("machine")) return std::nullopt;
    auto v = Vfsm::from_json(j["machine"], snap->symbols);
    if (!v) return std::nullopt;
    return std::move(v).value();
  };
  auto unreadable = [](const storage::Model& m) {
    return Error{ErrorCode::kInternal, "the stored " + std::string(model_kind_name(m.kind)) + " of verb '" + m.verb + "' cannot be read"};
  };
  for (const auto& m : *pos) {
    auto v = std::find_if(verbs->begin(), verbs->end(), [&](const storage::Verb& x) { return x.name == m.verb; });
    if (v == verbs->end()) continue;
    auto machine = machine_of(m);
    if (!machine) {
      *error = unreadable(m);
      return nullptr;
    }
    VerbMachines vm;
    vm.verb = m.verb;
    vm.roles = v->roles;
    vm.positive = std::move(*machine);
    vm.positive_version = m.version;
    vm.contacts = ContactRule(kContactRelations, vm.roles);
    if (auto s = allow_training_contacts(store_, vm.verb, vm.contacts); !s) {
      *error = s.error();
      return nullptr;
    }
    snap->verbs.emplace(m.verb, std::move(vm));
  }
  for (const auto& m : *neg) {
    auto it = snap->verbs.find(m.verb);
    if (it == snap->verbs.end()) continue;
    auto machine = machine_of(m);
    if (!machine) {
      *error = unreadable(m);
      return nullptr;
    }
    it->second.negative = std::move(*machine);
    it->second.negative_version = m.version;
  }
  for (auto& [name, vm] : snap->verbs) {
    vm.fit = RoleFit(vm.roles, vm.positive, vm.negative, snap->symbols);
    vm.program = StreamingRecognizer::compile(&vm.positive, vm.negative_or_null());
  }
  return snap;
}

Result<RecognitionTarget> RecognitionModels::target(const RecognitionSnapshot& snap,
                                                    const std::vector<std::string>& verbs,
                                                    const RoleBinding& binding) {
  RecognitionTarget t;
  t.binding = binding;
  if (verbs.empty()) {
    for (const auto& [name, vm] : snap.verbs) t.verbs.push_back(&vm);
    if (t.verbs.empty()) {
      return Error{ErrorCode::kConflict, "no verb has a Verb FSM yet: upload a demonstration labelled success"};
    }
  } else {
    for (std::size_t i = 0; i < verbs.size(); ++i) {
      const std::string field = "verbs[" + std::to_string(i) + "]";
      auto it = snap.verbs.find(verbs[i]);
      if (it == snap.verbs.end()) {
        auto v = store_.find_verb(verbs[i]);
        if (!v) {
          if (v.error().code == ErrorCode::kNotFound) {
            return Error{ErrorCode::kNotFound, "no verb named '" + verbs[i] + "'", field};
          }
          return v.error();
        }
        return Error{ErrorCode::kConflict,
                     "verb '" + verbs[i] + "' has no Verb FSM yet: upload a demonstration labelled success", field};
      }
      if (std::find(t.verbs.begin(), t.verbs.end(), &it->second) == t.verbs.end()) t.verbs.push_back(&it->second);
    }
  }
  for (const auto& entry : binding) {
    const std::string& role = entry.first;  // not a structured binding: clang 14 cannot capture one
    const bool known = std::any_of(t.verbs.begin(), t.verbs.end(), [&](const VerbMachines* vm) {
      return std::find(vm->roles.begin(), vm->roles.end(), role) != vm->roles.end();
    });
    if (!known) {
      std::string roles;
      for (const auto* vm : t.verbs) {
        for (const auto& r : vm->roles) roles += (roles.empty() ? "" : ", ") + vm->verb + "." + r;
      }
      return Error{"'" + role + "' is not a role of the verbs asked for (roles: " + roles + ")", "binding." + role};
    }
  }
  for (const auto* vm : t.verbs) t.roles.push_back({vm->verb, vm->roles});
  return t;
}

}  // namespace verbd::api
