#include "semesh/stages.hpp"

namespace semesh {

// Out-of-line destructors give each interface a key function here, so its type
// information lives in libsemesh once and dynamic_cast works across plugin libraries.
Stage::~Stage() = default;
DataSource::~DataSource() = default;
Odometry::~Odometry() = default;
MaskSource::~MaskSource() = default;
ProjectionFilter::~ProjectionFilter() = default;
LabelTransfer::~LabelTransfer() = default;
Integrator::~Integrator() = default;
Uncertainty::~Uncertainty() = default;
Mesher::~Mesher() = default;
const std::vector<BlockIndex>& Mesher::lastRemeshed() const {
  static const std::vector<BlockIndex> kNone;
  return kNone;
}
bool Mesher::blockMesh(const BlockIndex&, SemanticMesh& out) const {
  out.clear();
  return false;
}

Exporter::~Exporter() = default;
Observer::~Observer() = default;

const char* stageKey(StageKind kind) {
  switch (kind) {
    case StageKind::DataSource: return "source";
    case StageKind::Odometry: return "odometry";
    case StageKind::MaskSource: return "masks";
    case StageKind::ProjectionFilter: return "filters";
    case StageKind::LabelTransfer: return "transfer";
    case StageKind::Integrator: return "integrator";
    case StageKind::Mesher: return "mesher";
    case StageKind::Uncertainty: return "uncertainty";
    case StageKind::Exporter: return "exporters";
    case StageKind::Observer: return "observers";
  }
  return "?";
}

const char* stageName(StageKind kind) {
  switch (kind) {
    case StageKind::DataSource: return "data source";
    case StageKind::Odometry: return "odometry";
    case StageKind::MaskSource: return "mask source";
    case StageKind::ProjectionFilter: return "projection filter";
    case StageKind::LabelTransfer: return "label transfer";
    case StageKind::Integrator: return "integrator";
    case StageKind::Mesher: return "mesher";
    case StageKind::Uncertainty: return "uncertainty";
    case StageKind::Exporter: return "exporter";
    case StageKind::Observer: return "observer";
  }
  return "?";
}

const std::vector<StageKind>& allStageKinds() {
  static const std::vector<StageKind> kinds{
      StageKind::DataSource, StageKind::Odometry,   StageKind::MaskSource,  StageKind::ProjectionFilter,
      StageKind::LabelTransfer, StageKind::Integrator, StageKind::Uncertainty, StageKind::Mesher,
      StageKind::Exporter,   StageKind::Observer};
  return kinds;
}


void toUnlabelled(const LidarCloud& in, LabelledCloud& out) {
  // Appended one by one into reserved room: resize() would first zero every point (a run's
  // scans are hundreds of megabytes of them), and each is written whole here anyway.
  out.points.clear();
  out.points.reserve(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const LidarPoint& s = in[i];
    LabelledPoint d;
    d.x = s.x;
    d.y = s.y;
    d.z = s.z;
    d.data[3] = 1.0f;
    d.intensity = s.intensity;
    d.t_ns = s.t_ns;
    d.ring = s.ring;
    d.label = kNoLabel;
    d.instance = 0;
    d.confidence = 0.0f;
    d.index = static_cast<std::uint32_t>(i);
    d.views = 0;
    out.points.push_back(d);
  }
  if (static_cast<std::size_t>(out.width) * out.height != in.size()) {  // as resize() sets them
    out.width = static_cast<std::uint32_t>(in.size());
    out.height = 1;
  }
}

}  // namespace semesh
