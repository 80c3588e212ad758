#include "core/teach/synthetic.h"

#include <cmath>
#include <algorithm>
#include <string>

#include "core/qual/allen.h"
#include "core/qual/random.h"

namespace verbd {

Dataset make_order_dataset(SymbolTable& symbols, const OrderDatasetOptions& o) {
  Rng rng(o.seed);
  std::vector<PropId> props;
  for (std::int32_t i = 0; i < o.propositions; ++i) {
    props.push_back(symbols.intern("P" + std::to_string(i) + "(a,b)"));
  }
  Dataset data;
  data.name = "generated-order";
  for (std::int32_t c = 0; c < o.classes; ++c) {
    const std::string label = "order" + std::to_string(c);
    data.classes.push_back(label);
    std::vector<PropId> order = props;
    if (c > 0) rng.shuffle(order);  // class 0 keeps the natural order
    for (std::int32_t k = 0; k < o.per_class; ++k) {
      Episode e;
      e.id = label + "-" + std::to_string(k);
      e.label = label;
      std::int32_t t = static_cast<std::int32_t>(rng.between(0, 3));
      for (PropId p : order) {
        const auto len = static_cast<std::int32_t>(rng.between(3, 8));
        e.fluents.push_back({p, t, t + len});
        // The next one starts 1–3 steps after this one ends: always
        // `before`, within the window, so the order is in every episode.
        t += len + static_cast<std::int32_t>(rng.between(1, 3));
      }
      const std::int32_t span = trace_length(e.fluents);
      for (std::int32_t n = 0; n < o.noise; ++n) {
        const PropId p = props[rng.below(props.size())];
        const auto s = static_cast<std::int32_t>(rng.between(0, std::max(1, span - 2)));
        e.fluents.push_back({p, s, s + static_cast<std::int32_t>(rng.between(1, 3))});
      }
      e.length = trace_length(e.fluents);
      data.episodes.push_back(std::move(e));
    }
  }
  std::sort(data.classes.begin(), data.classes.end());
  return data;
}

namespace {

struct Segment {
  std::int32_t prop;  // vocabulary index
  std::int32_t len;
};

// Lays tracks of segments back to back; returns the fluents.
std::vector<Fluent> lay_out(const std::vector<std::vector<Segment>>& tracks,
                            const std::vector<PropId>& vocab) {
  std::vector<Fluent> out;
  for (const auto& track : tracks) {
    std::int32_t t = 0;
    for (const Segment& s : track) {
      out.push_back({vocab[static_cast<std::size_t>(s.prop)], t, t + s.len});
      t += s.len;
    }
  }
  return out;
}

}  // namespace

Dataset make_long_dataset(SymbolTable& symbols, const LongDatasetOptions& o) {
  Rng rng(o.seed);
  std::vector<PropId> vocab;
  for (std::int32_t i = 0; i < o.vocabulary; ++i) {
    vocab.push_back(symbols.intern("R" + std::to_string(i % 7) + "(o" + std::to_string(i) + ",x)"));
  }
  auto random_segment = [&] {
    return Segment{static_cast<std::int32_t>(rng.below(vocab.size())),
                   static_cast<std::int32_t>(rng.between(2, 8))};
  };
  // Calibrate: tokens grow linearly with the segments per track.
  std::int32_t per_track = 50;
  {
    std::vector<std::vector<Segment>> pilot(static_cast<std::size_t>(o.tracks));
    for (auto& tr : pilot) {
      for (std::int32_t i = 0; i < per_track; ++i) tr.push_back(random_segment());
    }
    const auto n = make_sequence(lay_out(pilot, vocab), symbols).size();
    per_track = std::max<std::int32_t>(
        1, static_cast<std::int32_t>(static_cast<double>(per_track) * o.target_tokens /
                                     std::max<std::size_t>(n, 1)));
  }
  Dataset data;
  data.name = "generated-long";
  for (std::int32_t c = 0; c < o.classes; ++c) {
    const std::string label = "class" + std::to_string(c);
    data.classes.push_back(label);
    std::vector<std::vector<Segment>> templ(static_cast<std::size_t>(o.tracks));
    for (auto& tr : templ) {
      for (std::int32_t i = 0; i < per_track; ++i) tr.push_back(random_segment());
    }
    for (std::int32_t k = 0; k < o.per_class; ++k) {
      auto tracks = templ;
      for (auto& tr : tracks) {
        for (auto& s : tr) {
          if (rng.uniform() < o.noise) s = random_segment();
          s.len = std::max<std::int32_t>(1, s.len + static_cast<std::int32_t>(rng.between(-1, 1)));
        }
      }
      Episode e;
      e.id = label + "-" + std::to_string(k);
      e.label = label;
      e.fluents = lay_out(tracks, vocab);
      e.length = trace_length(e.fluents);
      data.episodes.push_back(std::move(e));
    }
  }
  return data;
}

namespace {

struct Point {
  double x = 0, y = 0;
};

// One coordinate's level per step as back-to-back fluents.
void level_fluents(const std::vector<std::int32_t>& level, const std::string& name,
                   SymbolTable& symbols, std::vector<Fluent>& out) {
  std::size_t start = 0;
  for (std::size_t t = 1; t <= level.size(); ++t) {
    if (t == level.size() || level[t] != level[start]) {
      out.push_back({symbols.intern(name + "=" + std::to_string(level[start])),
                     static_cast<std::int32_t>(start), static_cast<std::int32_t>(t)});
      start = t;
    }
  }
}

}  // namespace

Dataset make_pursuit_dataset(SymbolTable& symbols, const PursuitDatasetOptions& o) {
  Dataset data;
  data.name = "generated-pursuit";
  data.classes = {"chase", "flee"};
  const double margin = 0.5;
  auto clamp = [&](double v) { return std::clamp(v, margin, o.room - margin); };
  auto level = [&](double v) {
    return std::clamp(static_cast<std::int32_t>(v / o.room * o.levels), 0, o.levels - 1);
  };
  for (const std::string& label : data.classes) {
    for (std::int32_t k = 0; k < o.per_class; ++k) {
      // Episode k of either class draws the same chase: flee's episode k is
      // chase's with the agents' names exchanged.
      Rng rng(o.seed * 1000003u + static_cast<std::uint64_t>(k));
      Point pursuer{rng.uniform(margin, o.room - margin), rng.uniform(margin, o.room - margin)};
      Point evader{rng.uniform(margin, o.room - margin), rng.uniform(margin, o.room - margin)};
      std::vector<std::int32_t> px, py, ex, ey;
      for (std::int32_t t = 0; t < o.steps; ++t) {
        px.push_back(level(pursuer.x));
        py.push_back(level(pursuer.y));
        ex.push_back(level(evader.x));
        ey.push_back(level(evader.y));
        const double towards = std::atan2(evader.y - pursuer.y, evader.x - pursuer.x);
        const double hp = towards + rng.uniform(-o.heading_noise, o.heading_noise);
        const double he = towards + rng.uniform(-o.heading_noise, o.heading_noise);
        pursuer = {clamp(pursuer.x + o.pursuer_speed * std::cos(hp)),
                   clamp(pursuer.y + o.pursuer_speed * std::sin(hp))};
        // Away from the pursuer; a wall stops it on that axis (it slides along).
        evader = {clamp(evader.x + o.evader_speed * std::cos(he)),
                  clamp(evader.y + o.evader_speed * std::sin(he))};
      }
      const bool chase = label == "chase";
      const std::string first = chase ? "agent1" : "agent2", second = chase ? "agent2" : "agent1";
      Episode e;
      e.id = label + "-" + std::to_string(k);
      e.label = label;
      level_fluents(px, "x(" + first + ")", symbols, e.fluents);
      level_fluents(py, "y(" + first + ")", symbols, e.fluents);
      level_fluents(ex, "x(" + second + ")", symbols, e.fluents);
      level_fluents(ey, "y(" + second + ")", symbols, e.fluents);
      e.length = o.steps;
      data.episodes.push_back(std::move(e));
    }
  }
  return data;
}

}  // namespace verbd
