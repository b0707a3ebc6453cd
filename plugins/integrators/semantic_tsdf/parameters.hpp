#pragma once
// The semantic_tsdf plugin's parameters (names, defaults, ranges, help), apart from the
// stage so that the integrator's file holds only the integration.
#include <vector>

#include "fragment_folding.hpp"
#include "instance_tracker.hpp"
#include "segment_vetting.hpp"
#include "semesh/params.hpp"

namespace semesh::tsdf {

std::vector<ParamSpec> parameterSchema();

/// The instance layer's, the folding's and the vetting's settings read from the stage's
/// parameters (each off when what it builds on is: instances need semantics, folding
/// needs instances).
InstanceParams instanceParams(const ParamSet& p, bool semantics);
FragmentParams fragmentParams(const ParamSet& p, bool instances);
VettingParams vettingParams(const ParamSet& p, bool semantics);

}  // namespace semesh::tsdf
