#include "semesh/viewer/colouring.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "semesh/errors.hpp"
#include "semesh/util/numeric.hpp"

namespace semesh::view {

const std::vector<std::string>& colourModes() {
  static const std::vector<std::string> modes{"label", "instance", "s_sem", "s_geom", "category", "height", "error", "rgb"};
  return modes;
}

namespace {

constexpr float kNoLabel = 65535.0f;
constexpr std::size_t kLegendRows = 24;

void rampOver(const std::vector<float>& values, const ColourRequest& req, double lo, double hi, Colouring& c) {
  if (req.range) std::tie(lo, hi) = *req.range;
  c.scalar = true;
  c.lo = lo;
  c.hi = hi;
  const double span = hi > lo ? hi - lo : 1.0;
  c.colours.resize(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) c.colours[i] = std::isfinite(values[i]) ? scalarRamp((values[i] - lo) / span) : kNoValueGrey;
}

const ClassTable& tableOf(const ColourRequest& req) {
  static const ClassTable ade = ClassTable::ade20k();
  return req.classes ? *req.classes : ade;
}

std::pair<double, double> finiteRange(const std::vector<float>& values) {
  double lo = INFINITY, hi = -INFINITY;
  for (float v : values)
    if (std::isfinite(v)) {
      lo = std::min<double>(lo, v);
      hi = std::max<double>(hi, v);
    }
  if (!(lo <= hi)) return {0.0, 1.0};
  return {lo, hi};
}

}  // namespace

std::string effectiveMode(const ViewData& data, const ColourRequest& req) {
  const bool missing = (req.mode == "label" || req.mode == "instance") && !data.has(req.mode);
  if (!req.fall_back || !missing) return req.mode;
  return !data.points.empty() && data.rgb.size() == data.points.size() ? "rgb" : "height";
}

Colouring colourVertices(const ViewData& data, const ColourRequest& asked) {
  ColourRequest req = asked;
  req.mode = effectiveMode(data, asked);
  Colouring c;
  c.title = req.mode;
  const std::size_t n = data.points.size();
  const ClassTable& classes = tableOf(req);
  if (req.mode == "label") {
    const auto& labels = data.property("label", "--color label");
    c.title = "class";
    c.colours.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const float l = labels[i];
      const bool none = !(l >= 0 && l < kNoLabel);
      c.colours[i] = none ? kUnlabelledColour : classes.colourOf(static_cast<std::uint16_t>(l));
      ++c.counts[none ? -1 : static_cast<std::int64_t>(l)];
    }
  } else if (req.mode == "instance") {
    const auto& inst = data.property("instance", "--color instance");
    const std::vector<float>* labels = data.has("label") ? &data.property("label", "--color instance") : nullptr;
    c.title = "objects";
    c.colours.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto id = clampTo<std::int64_t>(inst[i]);
      c.colours[i] = id > 0 ? distinctColour(static_cast<std::uint32_t>(id)) : kNoValueGrey;
      ++c.counts[id > 0 ? id : 0];
      if (labels && id > 0) {
        const float l = (*labels)[i];
        ++c.instance_classes[id][l >= 0 && l < kNoLabel ? static_cast<std::int64_t>(l) : -1];
      }
    }
  } else if (req.mode == "s_sem" || req.mode == "s_geom") {
    rampOver(data.property(req.mode, "--color " + req.mode), req, 0.0, 1.0, c);
  } else if (req.mode == "category") {
    const auto& sem = data.property("s_sem", "--color category");
    const auto& geom = data.property("s_geom", "--color category");
    c.title = "uncertainty";
    c.colours.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const UncertaintyCategory k = categoryOf(sem[i], geom[i], req.tau_sem, req.tau_geom);
      c.colours[i] = categoryColour(k);
      ++c.counts[static_cast<std::int64_t>(k)];
    }
  } else if (req.mode == "height") {
    std::vector<float> z(n);
    for (std::size_t i = 0; i < n; ++i) z[i] = data.points[i].z();
    const auto [lo, hi] = finiteRange(z);
    rampOver(z, req, lo, hi, c);
  } else if (req.mode == "error") {
    const std::string name = data.has("distance") ? "distance" : "error";
    const auto& e = data.property(name, "--color error (semesh eval mesh writes it as 'distance')");
    rampOver(e, req, 0.0, finiteRange(e).second, c);
    c.title = "error [m]";
  } else if (req.mode == "rgb") {
    if (data.rgb.size() != n) throw DataError(data.source, "has no per-vertex colours (red, green, blue) for --color rgb; it has: " + data.describeProperties());
    c.colours = data.rgb;
  } else {
    const auto& values = data.property(req.mode, "--color " + req.mode);
    const auto [lo, hi] = finiteRange(values);
    rampOver(values, req, lo, hi, c);
  }
  if (!c.scalar) fillLegend(req, c);
  return c;
}

void addCounts(const Colouring& from, Colouring& into) {
  for (const auto& [id, n] : from.counts) into.counts[id] += n;
  for (const auto& [id, by_class] : from.instance_classes)
    for (const auto& [cls, n] : by_class) into.instance_classes[id][cls] += n;
}

namespace {

/// Instances named by their class: one row per class with its object count, most objects
/// first, then the surface in no object. An instance's class is its most frequent label.
void fillObjectLegend(const ClassTable& classes, Colouring& c) {
  std::map<std::int64_t, std::size_t> objects_of;  // class -> objects
  for (const auto& [id, by_class] : c.instance_classes) {
    std::int64_t best = -1;
    std::size_t best_n = 0;
    for (const auto& [cls, n] : by_class)
      if (n > best_n) {
        best = cls;
        best_n = n;
      }
    ++objects_of[best];
  }
  std::vector<std::pair<std::size_t, std::int64_t>> order;
  std::size_t total = 0;
  for (const auto& [cls, n] : objects_of) {
    order.emplace_back(n, cls);
    total += n;
  }
  std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  c.title = std::to_string(total) + (total == 1 ? " object" : " objects");
  for (const auto& [n, cls] : order) {
    if (c.legend.size() + 1 >= kLegendRows) {
      ++c.more;
      continue;
    }
    const std::string name = cls < 0 ? "unlabelled" : classes.nameOf(static_cast<std::uint16_t>(cls));
    const Rgb colour = cls < 0 ? kUnlabelledColour : classes.colourOf(static_cast<std::uint16_t>(cls));
    c.legend.emplace_back(name + ": " + std::to_string(n) + (n == 1 ? " object" : " objects"), colour);
  }
  const auto none = c.counts.find(0);
  if (none != c.counts.end() && none->second > 0) c.legend.emplace_back("in no object (stuff, remainder)", kNoValueGrey);
}

}  // namespace

void fillLegend(const ColourRequest& req, Colouring& c) {
  c.legend.clear();
  c.more = 0;
  if (req.mode == "rgb") return;
  const ClassTable& classes = tableOf(req);
  if (req.mode == "instance" && !c.instance_classes.empty()) {
    fillObjectLegend(classes, c);
    return;
  }
  auto entry = [&](std::int64_t id) -> std::pair<std::string, Rgb> {
    if (req.mode == "label") {
      if (id < 0) return {"unlabelled", kUnlabelledColour};
      const auto u = static_cast<std::uint16_t>(id);
      return {classes.nameOf(u), classes.colourOf(u)};
    }
    if (req.mode == "instance") {
      if (id == 0) return {"no instance", kNoValueGrey};
      return {"instance " + std::to_string(id), distinctColour(static_cast<std::uint32_t>(id))};
    }
    const auto k = static_cast<UncertaintyCategory>(id);
    return {categoryName(k), categoryColour(k)};
  };
  std::vector<std::pair<std::size_t, std::int64_t>> order;
  for (const auto& [id, n] : c.counts)
    if (n > 0) order.emplace_back(n, id);
  std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  for (const auto& [n, id] : order) {
    if (c.legend.size() == kLegendRows) ++c.more;
    else c.legend.push_back(entry(id));
  }
}

}  // namespace semesh::view
