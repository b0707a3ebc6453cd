#pragma once
// Per-vertex colours for the viewers' colouring modes, with what a legend needs. Pure
// (no VTK), so the modes are tested without a display.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "semesh/class_table.hpp"
#include "semesh/viewer/view_data.hpp"

namespace semesh::view {

/// The named modes; any other name colours by that per-vertex property on a ramp.
///   label     class colours from the class table (property `label`)
///   instance  a distinct colour per instance (property `instance`; 0 = none, grey)
///   s_sem     semantic uncertainty on a blue -> red ramp over [0, 1]
///   s_geom    geometric uncertainty, likewise
///   category  certain / semantic only / geometric only / both (s_sem, s_geom, tau)
///   height    z over the data's range
///   error     property `distance` (semesh eval mesh's error clouds) or `error`, from 0
///   rgb       the file's own colours
const std::vector<std::string>& colourModes();

struct ColourRequest {
  std::string mode = "label";
  const ClassTable* classes = nullptr;  ///< for label names and colours; null: ADE20K
  double tau_sem = 0.5, tau_geom = 0.5;
  std::optional<std::pair<double, double>> range;  ///< scalar modes: fixed [lo, hi]
  /// The mode is a default nobody asked for: a file without labels (a plain scan, a PCD)
  /// is coloured by its own colours, else by height, instead of refused.
  bool fall_back = false;
};

/// The mode `req` gives `data`: its own, or with fall_back what the file can show.
std::string effectiveMode(const ViewData& data, const ColourRequest& req);

struct Colouring {
  std::vector<Rgb> colours;  ///< per vertex
  std::string title;         ///< what the colours mean ("class", "s_geom", ...)
  bool scalar = false;       ///< a ramp over [lo, hi] rather than categories
  double lo = 0, hi = 1;
  /// Categories present, most frequent first (at most 24; the rest counted in `more`).
  std::vector<std::pair<std::string, Rgb>> legend;
  std::size_t more = 0;
  /// Categorical modes: vertices per category id (class id, -1 = unlabelled; instance id;
  /// UncertaintyCategory), so that legends of several pieces can be summed.
  std::map<std::int64_t, std::size_t> counts;
  /// Mode instance with a `label` property: per instance, vertices per class (summable like
  /// `counts`); the legend then names objects by class ("bench: 6 objects"), not by id.
  std::map<std::int64_t, std::map<std::int64_t, std::size_t>> instance_classes;
};

/// Adds `from`'s counts (and instance classes) to `into`'s, for legends over several pieces.
void addCounts(const Colouring& from, Colouring& into);

/// Throws DataError (naming the file and the property) when the data lacks what the mode
/// needs.
Colouring colourVertices(const ViewData& data, const ColourRequest& request);

/// Rebuilds `c.legend` / `c.more` from `c.counts` for a categorical mode.
void fillLegend(const ColourRequest& request, Colouring& c);

}  // namespace semesh::view
