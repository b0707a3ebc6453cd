#pragma once
// The uncertainty plugin's parameters (names, defaults, ranges, help), apart from the
// stage so that its file holds only the evidence and the scoring.
#include <vector>

#include "semesh/params.hpp"

namespace semesh::unc {

std::vector<ParamSpec> parameterSchema();

}  // namespace semesh::unc
