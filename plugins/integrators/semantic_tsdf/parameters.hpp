#pragma once
// The semantic_tsdf plugin's parameters (names, defaults, ranges, help), apart from the
// stage so that the integrator's file holds only the integration.
#include <vector>

#include "facing_check.hpp"
#include "fine_level.hpp"
#include "fragment_folding.hpp"
#include "instance_tracker.hpp"
#include "label_histogram.hpp"
#include "label_islands.hpp"
#include "segment_vetting.hpp"
#include "semesh/class_table.hpp"
#include "semesh/params.hpp"

namespace semesh::tsdf {

std::vector<ParamSpec> parameterSchema();

/// The instance layer's, the folding's and the vetting's settings read from the stage's
/// parameters (each off when what it builds on is: instances need semantics, folding
/// needs instances).
InstanceParams instanceParams(const ParamSet& p, bool semantics);
FragmentParams fragmentParams(const ParamSet& p, bool instances);
VettingParams vettingParams(const ParamSet& p, bool semantics);
/// The finer level's settings (off without semantics: the labels decide where it is);
/// refinement may use three quarters of the memory budget's `budget_blocks`.
FineLevelParams fineLevelParams(const ParamSet& p, const ClassTable& classes, bool semantics, std::size_t budget_blocks);
ConsolidationParams consolidationParams(const ParamSet& p, const FragmentParams& fragments);

/// The class table's rules as flat tables by label id (0..65535), looked up per point
/// without a map search.
struct ClassLookups {
  std::vector<float> f_label;          ///< truncation multiplier (eq. 3)
  std::vector<std::uint8_t> known;     ///< in the class table (an open table fuses the rest, counted)
  std::vector<std::uint8_t> drop_off;  ///< eq. 4a applies behind this class's surfaces
  /// Its segments become map instances (thing classes; a label outside the table may be a
  /// thing, so it keeps them too).
  std::vector<std::uint8_t> instanced;
  LabelRule label_rule;                ///< which label a voxel's histogram gives it (thin classes)
  FacingCheck facing;                  ///< floors seen from above, ceilings from below
};
ClassLookups classLookups(const ClassTable& classes, const ParamSet& p);

}  // namespace semesh::tsdf
