#include "semesh/util/grouped_points.hpp"

namespace semesh {

// Out-of-line destructors: the interfaces' type information lives in libsemesh once, so
// that the host's dynamic_cast finds them in objects made by plugins.
GroupedPointsSource::~GroupedPointsSource() = default;
GroupedPointsSink::~GroupedPointsSink() = default;

}  // namespace semesh
