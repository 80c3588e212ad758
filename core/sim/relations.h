// WW2D relations: turns object tracks (poses per step) into relational states
// (verbd::State over a SymbolTable). The relation set is the one table
// kRelationTable below; nothing else defines a relation.
//
// The extractor needs no Box2D world: a client may upload raw tracks (object
// states per step) and get the same propositions the simulator produces. The
// simulator passes the collisions it saw during an action's substeps; tracks
// without that information use circle overlap at the step itself.
//
// A RelationExtractor interns every proposition it can produce at
// construction (so extraction is allocation-light and never touches the
// table again); after construction it is immutable and safe to share
// between threads. It refers to nothing it does not own.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/qual/result.h"
#include "core/qual/state.h"
#include "core/qual/symbol_table.h"

namespace verbd::sim {

// An object's class. Agents move and have a heading; obstacles (places,
// waypoints) are sensors: agents pass through them, overlap is a collision.
enum class ObjectClass : std::uint8_t { kAgent, kObstacle };
const char* class_name(ObjectClass c);  // "agent" / "obstacle"
Result<ObjectClass> parse_class(const std::string& name);

// The kinematic state of one object at one step, in metres, radians, m/s and
// rad/s. Heading 0 points along +x; positive angles turn from +x towards +y.
struct ObjectState {
  double x = 0, y = 0, heading = 0, vx = 0, vy = 0, omega = 0;
  friend bool operator==(const ObjectState&, const ObjectState&) = default;
};

// What the extractor needs to know about an object besides its track.
struct TrackObject {
  std::string name;
  ObjectClass cls = ObjectClass::kAgent;
  double radius = 0.25;  // metres
};

enum class Relation : std::uint8_t {
  kCollision,
  kRightOf,
  kLeftOf,
  kInFrontOf,
  kBehind,
  kDistanceDecreased,
  kDistanceIncreased,
  kDistanceConstant,
};

struct RelationInfo {
  Relation relation;
  const char* name;     // the proposition's relation name
  bool agent_first;     // only produced when the first argument is an agent
  const char* meaning;  // the definition, for documentation and --help
};

// Geometry constants of the table, in metres and radians.
// Two circles touch when their centres are closer than the sum of the radii
// plus this slop (Box2D keeps resting contacts b2_linearSlop = 5 mm apart
// or overlapping; the slop makes a resting contact count as touching).
inline constexpr double kContactSlop = 0.005;
// A centre distance that changes by at most this much between consecutive
// steps is constant (an agent at rest still drifts by micrometres).
inline constexpr double kDistanceTolerance = 0.005;
// Bearing sectors (θ = bearing of x relative to the agent's heading, in
// (−π, π]): front |θ| < π/4 − kSectorMargin; behind |θ| > 3π/4 + kSectorMargin;
// otherwise right for θ > 0 and left for θ < 0.
inline constexpr double kSectorMargin = 0.1;

// The relation table. For ordered pairs (a, b) of distinct objects (the
// room's walls are never objects):
inline constexpr std::array<RelationInfo, 8> kRelationTable{{
    {Relation::kCollision, "Collision", false,
     "a and b touch or overlap (circle distance < ra + rb + slop) at any substep of the action; "
     "symmetric"},
    {Relation::kRightOf, "RightOf", true,
     "b lies to the agent a's right: bearing θ of b from a's heading in [π/4−0.1, 3π/4+0.1], θ > 0 "
     "(the side the R action turns to); not while colliding"},
    {Relation::kLeftOf, "LeftOf", true,
     "b lies to the agent a's left: θ in [−3π/4−0.1, −π/4+0.1]; not while colliding"},
    {Relation::kInFrontOf, "InFrontOf", true,
     "b lies ahead of the agent a: |θ| < π/4 − 0.1; not while colliding"},
    {Relation::kBehind, "Behind", true,
     "b lies behind the agent a: |θ| > 3π/4 + 0.1; not while colliding"},
    {Relation::kDistanceDecreased, "DistanceDecreased", false,
     "the centre distance fell by more than 5 mm since the previous step"},
    {Relation::kDistanceIncreased, "DistanceIncreased", false,
     "the centre distance grew by more than 5 mm since the previous step"},
    {Relation::kDistanceConstant, "DistanceConstant", false,
     "the centre distance changed by at most 5 mm since the previous step"},
}};

// Row-major n × n symmetric matrix of "touched during the action" flags.
using CollisionMatrix = std::vector<std::uint8_t>;

// True when the two circles touch (see kContactSlop).
bool circles_touch(const ObjectState& a, double ra, const ObjectState& b, double rb);

// The bearing relation (kRightOf, kLeftOf, kInFrontOf or kBehind) of a point
// at relative angle `theta` (any real; normalised here) from a heading.
Relation bearing_relation(double theta);

// Bearing of `to` seen from `from`, relative to from.heading, in (−π, π].
double relative_bearing(const ObjectState& from, const ObjectState& to);

// Normalises an angle into (−π, π].
double normalize_angle(double a);

class RelationExtractor {
 public:
  // Interns every proposition the objects can produce into `symbols`.
  RelationExtractor(std::vector<TrackObject> objects, SymbolTable& symbols);

  const std::vector<TrackObject>& objects() const { return objects_; }

  // The relational state of step `cur`. `prev` is the previous step (null at
  // the first step: no Distance* relations then). `collided`, when given, is
  // the n × n matrix of contacts seen during the action; it is OR-ed with
  // the overlap at `cur`. Frames must hold one state per object.
  State extract(const std::vector<ObjectState>& cur, const std::vector<ObjectState>* prev,
                const CollisionMatrix* collided) const;

  // The id of Rel(objects[a], objects[b]), or nullopt when the table does
  // not produce it for that pair.
  std::optional<PropId> prop(Relation r, std::size_t a, std::size_t b) const;

 private:
  static constexpr PropId kNone = ~PropId{0};
  std::size_t index(Relation r, std::size_t a, std::size_t b) const {
    return (a * objects_.size() + b) * kRelationTable.size() + static_cast<std::size_t>(r);
  }
  std::vector<TrackObject> objects_;
  std::vector<PropId> ids_;  // by index(); kNone where not produced
};

// Uploaded tracks: frames[t][i] is object i at step t. Errors name the frame
// whose size does not match the objects, or a non-finite value
// ("frames[3][1].x"), or duplicate / empty object names.
Result<Pmts> extract_states(const std::vector<TrackObject>& objects,
                            const std::vector<std::vector<ObjectState>>& frames, SymbolTable& symbols);

}  // namespace verbd::sim
