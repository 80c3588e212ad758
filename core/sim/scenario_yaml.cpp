#include "core/sim/scenario_yaml.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "core/qual/utf8.h"

namespace verbd::sim {

namespace {

// The teacher files' units.
constexpr double kLengthUnit = 0.2;                     // metres per x/y unit
constexpr double kAngleUnit = std::numbers::pi / 4.0;  // radians per heading unit

std::string scalar_text(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "nothing";
}

class DocumentReader {
 public:
  DocumentReader(const std::string& source, std::size_t index)
      : prefix_(source + ": document " + std::to_string(index)) {}

  Error error(const std::string& field, const std::string& message) const {
    return Error{message, field.empty() ? prefix_ : prefix_ + ": " + field};
  }

  Result<double> number(const YAML::Node& map, const char* key, const std::string& field, bool required,
                        double fallback) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined() || n.IsNull()) {
      if (required) return error(field, "required number is missing");
      return fallback;
    }
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
      return error(field, "expected a number, got '" + scalar_text(n) + "'");
    }
    return v;
  }

  Result<std::string> string(const YAML::Node& map, const char* key, const std::string& field) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined() || n.IsNull()) return error(field, "required string is missing");
    if (!n.IsScalar()) return error(field, "expected a string, got " + scalar_text(n));
    return n.Scalar();
  }

 private:
  std::string prefix_;
};

Result<Scenario> read_document(const YAML::Node& doc, const std::string& source, std::size_t index,
                               const std::string& default_verb) {
  const DocumentReader r(source, index);
  if (!doc.IsMap()) return r.error("", "expected a mapping with 'start' and 'actions', got " + scalar_text(doc));
  Scenario s;
  s.source = source + "#" + std::to_string(index);
  s.verb = default_verb;
  if (doc["verb"].IsDefined()) {
    auto verb = r.string(doc, "verb", "verb");
    if (!verb) return verb.error();
    if (find_verb(*verb) == nullptr) return r.error("verb", "unknown verb '" + *verb + "'");
    s.verb = *verb;
  }
  const YAML::Node start = doc["start"];
  if (!start.IsDefined() || !start.IsSequence()) {
    return r.error("start", start.IsDefined() ? "expected a list of objects, got " + scalar_text(start)
                                              : "required list of objects is missing");
  }
  for (std::size_t i = 0; i < start.size(); ++i) {
    const YAML::Node o = start[i];
    const std::string field = "start[" + std::to_string(i) + "]";
    if (!o.IsMap()) return r.error(field, "expected an object with name, className, attributes");
    ObjectSpec spec;
    auto name = r.string(o, "name", field + ".name");
    if (!name) return name.error();
    spec.name = *name;
    auto cls_name = r.string(o, "className", field + ".className");
    if (!cls_name) return cls_name.error();
    auto cls = parse_class(*cls_name);
    if (!cls) return r.error(field + ".className", cls.error().message);
    spec.cls = *cls;
    const YAML::Node attrs = o["attributes"];
    const std::string af = field + ".attributes";
    if (!attrs.IsDefined() || !attrs.IsMap()) return r.error(af, "required mapping of x, y, heading, … is missing");
    const double default_radius = spec.cls == ObjectClass::kAgent ? kAgentRadius : kObstacleRadius;
    struct Field {
      const char* key;
      double* target;
      double scale;
      bool required;
      double fallback;
    };
    const Field fields[] = {{"x", &spec.start.x, kLengthUnit, true, 0},
                            {"y", &spec.start.y, kLengthUnit, true, 0},
                            {"heading", &spec.start.heading, kAngleUnit, false, 0},
                            {"vx", &spec.start.vx, kLengthUnit, false, 0},
                            {"vy", &spec.start.vy, kLengthUnit, false, 0},
                            {"vtheta", &spec.start.omega, kAngleUnit, false, 0},
                            {"radius", &spec.radius, 1.0, false, default_radius}};
    for (const Field& f : fields) {
      auto v = r.number(attrs, f.key, af + "." + f.key, f.required, f.fallback);
      if (!v) return v.error();
      *f.target = *v * f.scale;
    }
    if (attrs["shape-type"].IsDefined() && attrs["shape-type"].IsScalar() && attrs["shape-type"].Scalar() != "circle") {
      return r.error(af + ".shape-type", "only 'circle' is supported, got '" + attrs["shape-type"].Scalar() + "'");
    }
    s.objects.push_back(std::move(spec));
  }
  const YAML::Node actions = doc["actions"];
  if (actions.IsDefined() && !actions.IsNull()) {
    if (!actions.IsSequence()) return r.error("actions", "expected a list of 'agent FLRB' items");
    for (std::size_t i = 0; i < actions.size(); ++i) {
      const std::string field = "actions[" + std::to_string(i) + "]";
      if (!actions[i].IsScalar()) return r.error(field, "expected 'agent FLRB' such as 'person 1000'");
      const std::string text = actions[i].Scalar();
      std::istringstream words(text);
      std::vector<std::string> tokens;
      for (std::string w; words >> w;) tokens.push_back(w);
      if (tokens.size() < 2 || tokens.size() % 2 != 0) {
        return r.error(field, "expected 'agent FLRB' such as 'person 1000', got '" + text + "'");
      }
      for (std::size_t k = 0; k < tokens.size(); k += 2) {
        auto action = parse_action(tokens[k + 1]);
        if (!action) return r.error(field, action.error().message);
        s.actions.push_back({tokens[k], *action});
      }
      if (tokens.size() > 2) {
        s.warnings.push_back(source + ": document " + std::to_string(index) + ": " + field + ": '" + text +
                             "' holds " + std::to_string(tokens.size() / 2) +
                             " actions (a missing comma?); read as " + std::to_string(tokens.size() / 2) +
                             " separate actions");
      }
    }
  }
  if (Status st = validate_scenario(s); !st) {
    // validate_scenario names fields as objects[i].x; the file calls them
    // start[i].attributes.x (and ω vtheta).
    std::string where = st.error().where;
    if (where.rfind("objects", 0) == 0) {
      where = "start" + where.substr(7);
      const auto dot = where.rfind('.');
      if (dot != std::string::npos) {
        std::string field = where.substr(dot + 1);
        if (field != "name" && field != "className") {
          if (field == "omega") field = "vtheta";
          where = where.substr(0, dot) + ".attributes." + field;
        }
      }
    }
    return r.error(where, st.error().message);
  }
  return s;
}

std::string units(double value, double unit) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", value / unit);
  std::string s = buf;
  return s == "-0" ? "0" : s;
}

// Counts the documents of a YAML stream without building them.
class DocumentCounter final : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark& mark) override {
    ++documents;
    last = mark;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
  std::size_t documents = 0;
  YAML::Mark last;
};

// YAML::LoadAll, bounded. yaml-cpp 0.7 loops for ever on some malformed
// streams (a lone ",": jbeder/yaml-cpp#1040, fixed upstream in PR #1319),
// adding an empty document each turn until memory runs out. A stream has at
// most one document more than it has `---` and `...` markers, so a first pass
// that counts documents stops there with a syntax error; the second builds
// them. Throws YAML::Exception as LoadAll does.
std::vector<YAML::Node> load_all_documents(const std::string& text) {
  std::size_t markers = 0;
  for (const char* m : {"---", "..."}) {
    for (auto at = text.find(m); at != std::string::npos; at = text.find(m, at + 3)) ++markers;
  }
  std::istringstream in(text);
  YAML::Parser parser(in);
  DocumentCounter counter;
  while (parser.HandleNextDocument(counter)) {
    if (counter.documents > markers + 1) throw YAML::ParserException(counter.last, "unexpected character");
  }
  return YAML::LoadAll(text);
}

}  // namespace

Result<std::vector<Scenario>> parse_scenarios_yaml(std::string_view text, const std::string& source,
                                                   const std::string& default_verb) {
  // Scenario text ends up in names and JSON (whose writer throws on bad
  // UTF-8): a bad byte is an error naming its line, before yaml-cpp reads it.
  if (auto at = first_invalid_utf8(text)) {
    const auto before = text.substr(0, *at);
    const auto line = std::count(before.begin(), before.end(), '\n') + 1;
    const auto line_start = before.rfind('\n');
    const auto column = *at - (line_start == std::string_view::npos ? 0 : line_start + 1) + 1;
    char byte[8];
    std::snprintf(byte, sizeof byte, "0x%02X", static_cast<unsigned char>(text[*at]));
    return Error{std::string("invalid UTF-8 (byte ") + byte + "); scenario files must be UTF-8 text",
                 source + ":" + std::to_string(line) + ":" + std::to_string(column)};
  }
  std::vector<YAML::Node> docs;
  try {
    docs = load_all_documents(std::string(text));
  } catch (const YAML::Exception& e) {
    return Error{"YAML syntax error: " + e.msg,
                 source + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1)};
  }
  std::vector<Scenario> out;
  try {
    for (std::size_t i = 0; i < docs.size(); ++i) {
      // A trailing `---` yields an empty last document: not a scenario.
      if (docs[i].IsNull() && i + 1 == docs.size() && i > 0) break;
      auto s = read_document(docs[i], source, i, default_verb);
      if (!s) return s.error();
      out.push_back(std::move(s).value());
    }
  } catch (const YAML::Exception& e) {  // yaml-cpp throws on some malformed accesses
    return Error{"malformed YAML: " + e.msg, source};
  }
  if (out.empty()) return Error{"no scenario documents found", source};
  return out;
}

Result<std::vector<Scenario>> load_scenarios(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"cannot open scenario file (does it exist and is it readable?)", path};
  std::ostringstream text;
  text << in.rdbuf();
  const std::filesystem::path p(path);
  const std::string stem = p.stem().string();
  return parse_scenarios_yaml(text.str(), p.filename().string(), find_verb(stem) != nullptr ? stem : "");
}

std::string scenarios_to_yaml(const std::vector<Scenario>& scenarios) {
  std::ostringstream out;
  for (const Scenario& s : scenarios) {
    out << "---\n";
    if (!s.verb.empty()) out << "verb: " << s.verb << "\n";
    out << "start:\n";
    for (const ObjectSpec& o : s.objects) {
      out << "  - name: " << o.name << "\n    className: " << class_name(o.cls) << "\n"
          << "    attributes: {x: " << units(o.start.x, kLengthUnit) << ", y: " << units(o.start.y, kLengthUnit)
          << ", heading: " << units(o.start.heading, kAngleUnit) << ", vx: " << units(o.start.vx, kLengthUnit)
          << ", vy: " << units(o.start.vy, kLengthUnit) << ", vtheta: " << units(o.start.omega, kAngleUnit)
          << ", shape-type: circle, radius: " << units(o.radius, 1.0) << "}\n";
    }
    out << "actions: [";
    for (std::size_t i = 0; i < s.actions.size(); ++i) {
      if (i > 0) out << (i % 8 == 0 ? ",\n          " : ", ");
      out << s.actions[i].agent << " " << s.actions[i].action.str();
    }
    out << "]\n";
  }
  return out.str();
}

}  // namespace verbd::sim
