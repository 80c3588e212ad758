#include "core/teach/figure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

namespace verbd {

namespace {

// Geometry, in SVG user units (px).
constexpr double kPanelW = 220, kPanelH = 170;   // plot area of a panel
constexpr double kLeft = 70, kTop = 70;          // room for row labels and the legend
constexpr double kGapX = 40, kGapY = 70;         // between panels (tick labels, titles)
constexpr double kRight = 20, kBottom = 50;

const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};

std::string fmt(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", x);
  std::string s = buf;
  // Trim trailing zeros: "10.50" → "10.5", "3.00" → "3".
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// A tick step of 1, 2 or 5 × 10^k giving at most ~7 ticks over [1, max].
std::int32_t tick_step(std::int32_t max_episode) {
  for (std::int32_t base = 1;; base *= 10) {
    for (std::int32_t m : {1, 2, 5}) {
      if (max_episode / (m * base) <= 7) return m * base;
    }
  }
}

struct Panel {
  double x0, y0;               // top-left of the plot area
  std::int32_t max_episode;    // x runs over [1, max_episode]
  double x(double episode) const {
    const double span = std::max(1, max_episode - 1);
    return x0 + (max_episode <= 1 ? kPanelW / 2 : (episode - 1) / span * kPanelW);
  }
  double y(double v) const { return y0 + (1 - std::clamp(v, 0.0, 1.0)) * kPanelH; }
};

void draw_axes(std::string& out, const Panel& p, const std::string& title, const std::string& ylabel,
               bool show_xlabel) {
  out += "<rect class=\"frame\" x=\"" + fmt(p.x0) + "\" y=\"" + fmt(p.y0) + "\" width=\"" + fmt(kPanelW) +
         "\" height=\"" + fmt(kPanelH) + "\" fill=\"none\" stroke=\"#444\"/>\n";
  for (int k = 0; k <= 4; ++k) {
    const double v = k / 4.0;
    const double y = p.y(v);
    out += "<line x1=\"" + fmt(p.x0 - 4) + "\" y1=\"" + fmt(y) + "\" x2=\"" + fmt(p.x0) + "\" y2=\"" + fmt(y) +
           "\" stroke=\"#444\"/>\n";
    if (k > 0 && k < 4) {
      out += "<line x1=\"" + fmt(p.x0) + "\" y1=\"" + fmt(y) + "\" x2=\"" + fmt(p.x0 + kPanelW) + "\" y2=\"" +
             fmt(y) + "\" stroke=\"#ddd\"/>\n";
    }
    out += "<text x=\"" + fmt(p.x0 - 7) + "\" y=\"" + fmt(y + 4) + "\" text-anchor=\"end\">" + fmt(v) + "</text>\n";
  }
  const std::int32_t step = tick_step(p.max_episode);
  for (std::int32_t e = 1; e <= p.max_episode; e += (e == 1 && step > 1 ? step - 1 : step)) {
    const double x = p.x(e);
    out += "<line x1=\"" + fmt(x) + "\" y1=\"" + fmt(p.y0 + kPanelH) + "\" x2=\"" + fmt(x) + "\" y2=\"" +
           fmt(p.y0 + kPanelH + 4) + "\" stroke=\"#444\"/>\n";
    out += "<text x=\"" + fmt(x) + "\" y=\"" + fmt(p.y0 + kPanelH + 16) + "\" text-anchor=\"middle\">" +
           std::to_string(e) + "</text>\n";
  }
  if (!title.empty()) {
    out += "<text class=\"title\" x=\"" + fmt(p.x0 + kPanelW / 2) + "\" y=\"" + fmt(p.y0 - 10) +
           "\" text-anchor=\"middle\" font-weight=\"bold\">" + escape(title) + "</text>\n";
  }
  if (show_xlabel) {
    out += "<text x=\"" + fmt(p.x0 + kPanelW / 2) + "\" y=\"" + fmt(p.y0 + kPanelH + 34) +
           "\" text-anchor=\"middle\">episode</text>\n";
  }
  if (!ylabel.empty()) {
    const double cx = p.x0 - 45, cy = p.y0 + kPanelH / 2;
    out += "<text x=\"" + fmt(cx) + "\" y=\"" + fmt(cy) + "\" text-anchor=\"middle\" transform=\"rotate(-90 " +
           fmt(cx) + " " + fmt(cy) + ")\">" + escape(ylabel) + "</text>\n";
  }
}

// One curve with error bars; `value` gives (y, se) of a point or nothing.
void draw_curve(std::string& out, const Panel& p, const CurveSummary& c, const std::string& colour,
                const std::function<std::optional<std::pair<double, double>>(const CurvePoint&)>& value) {
  std::string points, bars;
  for (const CurvePoint& pt : c.per_episode) {
    if (pt.episode < 1) continue;
    const auto v = value(pt);
    if (!v) continue;
    const double x = p.x(pt.episode);
    points += (points.empty() ? "" : " ") + fmt(x) + "," + fmt(p.y(v->first));
    if (v->second > 0) {
      bars += "<line class=\"errorbar\" x1=\"" + fmt(x) + "\" y1=\"" + fmt(p.y(v->first - v->second)) + "\" x2=\"" +
              fmt(x) + "\" y2=\"" + fmt(p.y(v->first + v->second)) + "\" stroke=\"" + colour + "\"/>\n";
    }
  }
  if (points.empty()) return;
  out += "<polyline class=\"curve\" data-model=\"" + escape(c.model) + "\" points=\"" + points +
         "\" fill=\"none\" stroke=\"" + colour + "\" stroke-width=\"2\"/>\n";
  out += bars;
}

}  // namespace

std::string learning_curve_svg(const std::vector<CurveSummary>& curves, const std::vector<std::string>& verbs,
                               const std::vector<std::string>& models) {
  const double width = kLeft + static_cast<double>(verbs.size()) * (kPanelW + kGapX) - kGapX + kRight;
  const double height = kTop + 2 * kPanelH + kGapY + kBottom;
  auto find = [&](const std::string& verb, const std::string& model) -> const CurveSummary* {
    for (const auto& c : curves) {
      if (c.verb == verb && c.model == model) return &c;
    }
    return nullptr;
  };
  std::string out;
  out += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" + fmt(width) + "\" height=\"" +
         fmt(height) + "\" viewBox=\"0 0 " + fmt(width) + " " + fmt(height) +
         "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  out += "<rect x=\"0\" y=\"0\" width=\"" + fmt(width) + "\" height=\"" + fmt(height) + "\" fill=\"white\"/>\n";
  // Legend: one swatch per model.
  out += "<g class=\"legend\">\n";
  double lx = kLeft;
  for (std::size_t m = 0; m < models.size(); ++m) {
    const std::string colour = kPalette[m % std::size(kPalette)];
    out += "<line x1=\"" + fmt(lx) + "\" y1=\"18\" x2=\"" + fmt(lx + 24) + "\" y2=\"18\" stroke=\"" + colour +
           "\" stroke-width=\"2\"/>\n";
    out += "<text x=\"" + fmt(lx + 30) + "\" y=\"22\">" + escape(models[m]) + "</text>\n";
    lx += 90;
  }
  out += "<text x=\"" + fmt(lx) + "\" y=\"22\" fill=\"#666\">bars: ±1 standard error</text>\n";
  out += "</g>\n";
  for (std::size_t v = 0; v < verbs.size(); ++v) {
    std::int32_t max_episode = 1;
    for (const auto& m : models) {
      if (const CurveSummary* c = find(verbs[v], m); c && !c->per_episode.empty()) {
        max_episode = std::max(max_episode, c->per_episode.back().episode);
      }
    }
    for (int row = 0; row < 2; ++row) {
      const Panel p{kLeft + static_cast<double>(v) * (kPanelW + kGapX),
                    kTop + row * (kPanelH + kGapY), max_episode};
      out += "<g class=\"panel\" data-verb=\"" + escape(verbs[v]) + "\" data-row=\"" +
             (row == 0 ? "p_success" : "f1") + "\">\n";
      draw_axes(out, p, row == 0 ? verbs[v] : "", v == 0 ? (row == 0 ? "P(success)" : "F1") : "", true);
      for (std::size_t m = 0; m < models.size(); ++m) {
        const CurveSummary* c = find(verbs[v], models[m]);
        if (!c) continue;
        const std::string colour = kPalette[m % std::size(kPalette)];
        if (row == 0) {
          draw_curve(out, p, *c, colour, [](const CurvePoint& pt) {
            return std::optional<std::pair<double, double>>({pt.p_success, pt.p_success_se});
          });
        } else {
          draw_curve(out, p, *c, colour, [](const CurvePoint& pt) -> std::optional<std::pair<double, double>> {
            if (!pt.f1) return std::nullopt;
            return std::pair<double, double>{*pt.f1, pt.f1_se.value_or(0)};
          });
        }
      }
      out += "</g>\n";
    }
  }
  out += "</svg>\n";
  return out;
}

}  // namespace verbd
