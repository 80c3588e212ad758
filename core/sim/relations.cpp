#include "core/sim/relations.h"

#include <cmath>
#include <numbers>
#include <set>

namespace verbd::sim {

const char* class_name(ObjectClass c) { return c == ObjectClass::kAgent ? "agent" : "obstacle"; }

Result<ObjectClass> parse_class(const std::string& name) {
  if (name == "agent") return ObjectClass::kAgent;
  if (name == "obstacle") return ObjectClass::kObstacle;
  return Error{"unknown className '" + name + "' (expected 'agent' or 'obstacle')", ""};
}

double normalize_angle(double a) {
  constexpr double kTwoPi = 2 * std::numbers::pi;
  a = std::fmod(a, kTwoPi);
  if (a <= -std::numbers::pi) a += kTwoPi;
  if (a > std::numbers::pi) a -= kTwoPi;
  return a;
}

bool circles_touch(const ObjectState& a, double ra, const ObjectState& b, double rb) {
  const double dx = a.x - b.x, dy = a.y - b.y, reach = ra + rb + kContactSlop;
  return dx * dx + dy * dy < reach * reach;
}

double relative_bearing(const ObjectState& from, const ObjectState& to) {
  return normalize_angle(std::atan2(to.y - from.y, to.x - from.x) - from.heading);
}

Relation bearing_relation(double theta) {
  constexpr double kPi = std::numbers::pi;
  const double t = normalize_angle(theta), mag = std::fabs(t);
  if (mag < kPi / 4 - kSectorMargin) return Relation::kInFrontOf;
  if (mag > 3 * kPi / 4 + kSectorMargin) return Relation::kBehind;
  return t > 0 ? Relation::kRightOf : Relation::kLeftOf;
}

RelationExtractor::RelationExtractor(std::vector<TrackObject> objects, SymbolTable& symbols)
    : objects_(std::move(objects)) {
  const std::size_t n = objects_.size();
  ids_.assign(n * n * kRelationTable.size(), kNone);
  // Interned pair by pair in table order, so the ids are the same for the
  // same object list whatever the data.
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = 0; b < n; ++b) {
      if (a == b) continue;
      for (const RelationInfo& info : kRelationTable) {
        if (info.agent_first && objects_[a].cls != ObjectClass::kAgent) continue;
        ids_[index(info.relation, a, b)] =
            symbols.intern(std::string(info.name) + "(" + objects_[a].name + "," + objects_[b].name + ")");
      }
    }
  }
}

std::optional<PropId> RelationExtractor::prop(Relation r, std::size_t a, std::size_t b) const {
  if (a >= objects_.size() || b >= objects_.size() || a == b) return std::nullopt;
  const PropId id = ids_[index(r, a, b)];
  if (id == kNone) return std::nullopt;
  return id;
}

State RelationExtractor::extract(const std::vector<ObjectState>& cur, const std::vector<ObjectState>* prev,
                                 const CollisionMatrix* collided) const {
  const std::size_t n = objects_.size();
  std::vector<PropId> props;
  props.reserve(n * n * 3);
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = 0; b < n; ++b) {
      if (a == b) continue;
      const bool touching = (collided != nullptr && (*collided)[a * n + b] != 0) ||
                            circles_touch(cur[a], objects_[a].radius, cur[b], objects_[b].radius);
      if (touching) props.push_back(ids_[index(Relation::kCollision, a, b)]);
      if (objects_[a].cls == ObjectClass::kAgent && !touching) {
        props.push_back(ids_[index(bearing_relation(relative_bearing(cur[a], cur[b])), a, b)]);
      }
      if (prev != nullptr) {
        const double d1 = std::hypot(cur[a].x - cur[b].x, cur[a].y - cur[b].y);
        const double d0 = std::hypot((*prev)[a].x - (*prev)[b].x, (*prev)[a].y - (*prev)[b].y);
        const Relation r = d1 < d0 - kDistanceTolerance   ? Relation::kDistanceDecreased
                           : d1 > d0 + kDistanceTolerance ? Relation::kDistanceIncreased
                                                          : Relation::kDistanceConstant;
        props.push_back(ids_[index(r, a, b)]);
      }
    }
  }
  return State(std::move(props));
}

Result<Pmts> extract_states(const std::vector<TrackObject>& objects,
                            const std::vector<std::vector<ObjectState>>& frames, SymbolTable& symbols) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const std::string where = "objects[" + std::to_string(i) + "]";
    if (objects[i].name.empty()) return Error{"object name is empty", where + ".name"};
    if (!names.insert(objects[i].name).second) {
      return Error{"duplicate object name '" + objects[i].name + "'", where + ".name"};
    }
    if (!(objects[i].radius > 0) || !std::isfinite(objects[i].radius)) {
      return Error{"radius must be a positive number of metres", where + ".radius"};
    }
  }
  for (std::size_t t = 0; t < frames.size(); ++t) {
    const std::string where = "frames[" + std::to_string(t) + "]";
    if (frames[t].size() != objects.size()) {
      return Error{"has " + std::to_string(frames[t].size()) + " object states, expected " +
                       std::to_string(objects.size()) + " (one per object, in object order)",
                   where};
    }
    for (std::size_t i = 0; i < frames[t].size(); ++i) {
      const ObjectState& s = frames[t][i];
      const std::pair<const char*, double> fields[] = {{"x", s.x},   {"y", s.y},   {"heading", s.heading},
                                                       {"vx", s.vx}, {"vy", s.vy}, {"omega", s.omega}};
      for (const auto& [field, value] : fields) {
        if (!std::isfinite(value)) {
          return Error{"must be a finite number", where + "[" + std::to_string(i) + "]." + field};
        }
      }
    }
  }
  const RelationExtractor extractor(objects, symbols);
  Pmts out;
  out.reserve(frames.size());
  for (std::size_t t = 0; t < frames.size(); ++t) {
    out.push_back(extractor.extract(frames[t], t == 0 ? nullptr : &frames[t - 1], nullptr));
  }
  return out;
}

}  // namespace verbd::sim
