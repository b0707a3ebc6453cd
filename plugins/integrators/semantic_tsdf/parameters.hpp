#pragma once
// The semantic_tsdf plugin's parameters (names, defaults, ranges, help), apart from the
// stage so that the integrator's file holds only the integration.
#include <vector>

#include "semesh/params.hpp"

namespace semesh::tsdf {

std::vector<ParamSpec> parameterSchema();

}  // namespace semesh::tsdf
