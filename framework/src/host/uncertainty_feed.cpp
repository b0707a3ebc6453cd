#include "semesh/host/uncertainty_feed.hpp"

namespace semesh {

UncertaintyFeed::UncertaintyFeed(Integrator* integrator, Uncertainty* uncertainty) : uncertainty_(uncertainty) {
  auto* source = dynamic_cast<GroupedPointsSource*>(integrator);
  auto* sink = dynamic_cast<GroupedPointsSink*>(uncertainty);
  if (source && sink && sink->takesGroupedPoints() && source->keepGroupedPoints()) {
    source_ = source;
    sink_ = sink;
  }
}

void UncertaintyFeed::operator()(const LabelledCloud& points_L, const Eigen::Isometry3d& T_W_L) const {
  if (!uncertainty_) return;
  const GroupedScanPoints* grouped = source_ ? source_->groupedPoints() : nullptr;
  if (grouped) sink_->observeGrouped(*grouped);
  else uncertainty_->observe(points_L, T_W_L);
}

}  // namespace semesh
