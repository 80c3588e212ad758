#include "core/qual/fluent.h"

#include <algorithm>
#include <string>
#include <unordered_map>

namespace verbd {

std::vector<Fluent> fluents_from_pmts(const Pmts& trace) {
  std::vector<Fluent> out;
  std::unordered_map<PropId, std::int32_t> open;  // prop -> start
  const State empty;
  for (std::size_t t = 0; t <= trace.size(); ++t) {
    const State& now = t < trace.size() ? trace[t] : empty;
    const auto step = static_cast<std::int32_t>(t);
    for (auto it = open.begin(); it != open.end();) {
      if (!now.contains(it->first)) {
        out.push_back({it->first, it->second, step});
        it = open.erase(it);
      } else {
        ++it;
      }
    }
    for (PropId p : now.props()) open.try_emplace(p, step);
  }
  std::sort(out.begin(), out.end(), [](const Fluent& a, const Fluent& b) {
    if (a.start != b.start) return a.start < b.start;
    if (a.end != b.end) return a.end < b.end;
    return a.prop < b.prop;
  });
  return out;
}

Status validate_fluents(const std::vector<Fluent>& fluents) {
  for (std::size_t i = 0; i < fluents.size(); ++i) {
    const Fluent& f = fluents[i];
    const std::string where = "fluents[" + std::to_string(i) + "]";
    if (f.start < 0) return Error{"start " + std::to_string(f.start) + " is negative", where};
    if (f.end < f.start) {
      return Error{"end " + std::to_string(f.end) + " is before start " + std::to_string(f.start),
                   where};
    }
  }
  return Status::Ok();
}

std::int32_t trace_length(const std::vector<Fluent>& fluents) {
  std::int32_t n = 0;
  for (const Fluent& f : fluents) n = std::max(n, f.end);
  return n;
}

Result<Pmts> pmts_from_fluents(const std::vector<Fluent>& fluents, std::int32_t length) {
  if (length < 0) return Error{"length " + std::to_string(length) + " is negative", "length"};
  if (auto s = validate_fluents(fluents); !s) return s.error();
  for (std::size_t i = 0; i < fluents.size(); ++i) {
    const Fluent& f = fluents[i];
    if (f.end > length) {
      return Error{"end " + std::to_string(f.end) + " is past the trace length " +
                       std::to_string(length),
                   "fluents[" + std::to_string(i) + "]"};
    }
  }
  return states_of(fluents, length);
}

Pmts states_of(const std::vector<Fluent>& fluents, std::int32_t length) {
  std::vector<std::vector<PropId>> props(static_cast<std::size_t>(std::max(length, 0)));
  for (const Fluent& f : fluents) {
    for (std::int32_t t = std::max(f.start, 0); t < f.end && t < length; ++t) {
      props[static_cast<std::size_t>(t)].push_back(f.prop);
    }
  }
  Pmts out;
  out.reserve(props.size());
  for (auto& p : props) out.emplace_back(std::move(p));
  return out;
}

}  // namespace verbd
