#include "core/sim/tracks.h"

#include <string>

#include "core/sim/scenario.h"

namespace verbd::sim {

Result<Tracks> tracks_from_json(const nlohmann::json& j) {
  if (!j.is_object()) return Error{"tracks must be a JSON object with 'objects' and 'frames'", ""};
  Tracks t;
  if (!j.contains("objects") || !j["objects"].is_array()) return Error{"required list of objects", "objects"};
  if (j["objects"].size() > kMaxTrackObjects) {
    return Error{"at most " + std::to_string(kMaxTrackObjects) + " objects are accepted", "objects"};
  }
  for (std::size_t i = 0; i < j["objects"].size(); ++i) {
    const auto& o = j["objects"][i];
    const std::string where = "objects[" + std::to_string(i) + "]";
    if (!o.is_object()) return Error{"must be an object with name and className", where};
    TrackObject obj;
    if (!o.contains("name") || !o["name"].is_string()) return Error{"required string", where + ".name"};
    obj.name = o["name"].get<std::string>();
    if (!o.contains("className") || !o["className"].is_string()) {
      return Error{"required string 'agent' or 'obstacle'", where + ".className"};
    }
    auto cls = parse_class(o["className"].get<std::string>());
    if (!cls) return Error{cls.error().message, where + ".className"};
    obj.cls = *cls;
    obj.radius = obj.cls == ObjectClass::kAgent ? kAgentRadius : kObstacleRadius;
    if (o.contains("radius")) {
      if (!o["radius"].is_number()) return Error{"must be a number (metres)", where + ".radius"};
      obj.radius = o["radius"].get<double>();
    }
    t.objects.push_back(std::move(obj));
  }
  if (!j.contains("frames") || !j["frames"].is_array()) return Error{"required list of frames", "frames"};
  if (j["frames"].size() > kMaxTrackFrames) {
    return Error{"at most " + std::to_string(kMaxTrackFrames) + " frames are accepted", "frames"};
  }
  for (std::size_t f = 0; f < j["frames"].size(); ++f) {
    const auto& frame = j["frames"][f];
    const std::string where = "frames[" + std::to_string(f) + "]";
    if (!frame.is_array()) return Error{"must be a list of object states, one per object", where};
    std::vector<ObjectState> states;
    for (std::size_t i = 0; i < frame.size(); ++i) {
      const auto& s = frame[i];
      const std::string w = where + "[" + std::to_string(i) + "]";
      if (!s.is_object()) return Error{"must be an object with x and y", w};
      ObjectState st;
      const std::pair<const char*, double*> fields[] = {{"x", &st.x},   {"y", &st.y},   {"heading", &st.heading},
                                                        {"vx", &st.vx}, {"vy", &st.vy}, {"omega", &st.omega}};
      for (const auto& [key, target] : fields) {
        if (!s.contains(key)) {
          if (std::string_view(key) == "x" || std::string_view(key) == "y") return Error{"required number", w + "." + key};
          continue;
        }
        if (!s[key].is_number()) return Error{"must be a number", w + "." + key};
        *target = s[key].get<double>();
      }
      states.push_back(st);
    }
    t.frames.push_back(std::move(states));
  }
  return t;
}

nlohmann::json tracks_to_json(const Tracks& t) {
  nlohmann::json objects = nlohmann::json::array(), frames = nlohmann::json::array();
  for (const TrackObject& o : t.objects) {
    objects.push_back({{"name", o.name}, {"className", class_name(o.cls)}, {"radius", o.radius}});
  }
  for (const auto& frame : t.frames) {
    nlohmann::json f = nlohmann::json::array();
    for (const ObjectState& s : frame) {
      f.push_back({{"x", s.x}, {"y", s.y}, {"heading", s.heading}, {"vx", s.vx}, {"vy", s.vy}, {"omega", s.omega}});
    }
    frames.push_back(std::move(f));
  }
  return {{"objects", objects}, {"frames", frames}};
}

Result<Pmts> states_from_tracks(const Tracks& t, SymbolTable& symbols) {
  return extract_states(t.objects, t.frames, symbols);
}

}  // namespace verbd::sim
