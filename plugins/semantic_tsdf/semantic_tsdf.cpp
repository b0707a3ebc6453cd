// Integrator `semantic_tsdf`: label-aware TSDF fusion on the voxel-block map (paper eqs.
// 2-4). With `semantics: false` the same code path is the geometry-only baseline (fixed
// truncation, no label state), Voxblox's "simple" integrator.
#include <algorithm>
#include <cmath>
#include <tuple>
#include <map>
#include <unordered_map>

#include "fusion_rules.hpp"
#include "semesh/plugin.hpp"

namespace {

using namespace semesh;
using namespace semesh::tsdf;

struct Vote {
  std::map<std::uint16_t, std::pair<int, double>> by_label;  // count, sum of range * 1
  std::map<std::uint16_t, double> score_sum;
};

class SemanticTsdf : public Integrator {
 public:
  explicit SemanticTsdf(const StageInit& init) : classes_(init.classes) {
    const ParamSet& p = init.params;
    voxel_ = p.getDouble("voxel_size");
    mu0_ = p.getDouble("truncation_voxels") * voxel_;
    mu_min_ = p.getDouble("truncation_min_voxels") * voxel_;
    mu_max_ = p.getDouble("truncation_max_voxels") * voxel_;
    semantics_ = p.getBool("semantics");
    weighting_ = p.getString("weighting");
    fusion_.epsilon = p.getDouble("epsilon_voxels") * voxel_;
    fusion_.gamma = p.getDouble("sparsity_gamma");
    fusion_.w_max = p.getDouble("max_weight");
    fusion_.drop_off = p.getBool("drop_off");
    fusion_.sparsity = fusion_.gamma != 1.0;
    fusion_.normalization = p.getString("normalization") == "paper" ? Normalization::Paper : Normalization::Standard;
    min_range_ = p.getDouble("min_range");
    max_range_ = p.getDouble("max_range");
    edges_ = p.getDoubleList("range_buckets");
    mults_ = p.getDoubleList("range_multipliers");
    if (mults_.size() != edges_.size() + 1)
      throw p.error("range_multipliers", "needs one more entry than range_buckets (" + std::to_string(edges_.size() + 1) + ")");
    r0_ = p.getDouble("confidence_r0");
    lmu_ = p.getDouble("confidence_mu");
    lsigma_ = p.getDouble("confidence_sigma");
    use_scores_ = p.getBool("use_scores");
    merged_ = p.getString("strategy") == "merged";
    budget_blocks_ = static_cast<std::size_t>(p.getDouble("memory_budget_mb") * 1024 * 1024 / sizeof(SemanticMap::Block));
  }

  double voxelSize() const override { return voxel_; }

  void integrate(const LabelledCloud& pts, const Eigen::Isometry3d& T_W_L, SemanticMap& map, BlockIndexSet& changed) override {
    const Eigen::Vector3d o = T_W_L.translation();
    votes_.clear();
    std::int64_t skipped = 0, unknown = 0;
    bundles_.clear();
    for (const auto& q : pts.points) {
      const Eigen::Vector3d pL = q.getVector3fMap().cast<double>();
      const double r = pL.norm();
      if (!(r >= min_range_ && r <= max_range_)) {
        ++skipped;
        continue;
      }
      const Eigen::Vector3d pG = T_W_L * pL;
      if (merged_) {
        // Voxblox's "merged": the points that fall in one voxel are cast as one ray, from
        // their mean position with the sum of their weights.
        Bundle& b = bundles_[map.voxelIndexOf(pG)];
        b.sum_L += pL;
        b.w += baseWeight(pL, r);
        ++b.n;
        if (b.n == 1) b.first = &q;
      } else {
        castBand(map, pG, (pG - o) / r, truncation(map, pG, q, r), baseWeight(pL, r), changed);
      }
      if (semantics_ && q.label != kNoLabel) {
        if (!classes_.find(q.label)) ++unknown;  // an open class table: fused, counted
        auto& v = votes_[map.voxelIndexOf(pG)];
        auto& e = v.by_label[q.label];
        ++e.first;
        e.second += r;
        v.score_sum[q.label] += q.confidence;
      }
    }
    if (merged_) {
      // Deterministic order: sort the bundles by voxel index.
      std::vector<std::pair<VoxelIndex, const Bundle*>> order;
      order.reserve(bundles_.size());
      for (const auto& kv : bundles_) order.emplace_back(kv.first, &kv.second);
      std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
        return std::tie(a.first.x(), a.first.y(), a.first.z()) < std::tie(b.first.x(), b.first.y(), b.first.z());
      });
      for (const auto& [vi, b] : order) {
        const Eigen::Vector3d pL = b->sum_L / b->n;
        const double r = pL.norm();
        const Eigen::Vector3d pG = T_W_L * pL;
        castBand(map, pG, (pG - o) / r, truncation(map, pG, *b->first, r), b->w, changed);
      }
    }
    if (semantics_) fuseLabels(map);
    if (skipped && report_) report_->count("integrator.points_out_of_range", skipped);
    if (unknown && report_) report_->count("integrator.labels_outside_class_table", unknown);
  }

 private:
  struct VoxelHash {
    std::size_t operator()(const VoxelIndex& v) const noexcept { return BlockIndexHash{}(v); }
  };
  struct Bundle {
    Eigen::Vector3d sum_L = Eigen::Vector3d::Zero();
    double w = 0;
    int n = 0;
    const LabelledPoint* first = nullptr;
  };

  double truncation(const SemanticMap& map, const Eigen::Vector3d& pG, const LabelledPoint& q, double r) const {
    if (!semantics_) return mu0_;
    // The majority-voted label of the voxel the point falls in, else the point's own.
    std::uint16_t l = kNoLabel;
    if (const SemanticVoxel* v = map.voxel(map.voxelIndexOf(pG))) l = v->label;
    if (l == kNoLabel) l = q.label;
    const ClassInfo* c = l == kNoLabel ? nullptr : classes_.find(l);
    return dynamicTruncation(mu0_, c ? c->truncation_multiplier : 1.0, rangeMultiplier(r, edges_, mults_), mu_min_, mu_max_);
  }

  double baseWeight(const Eigen::Vector3d& pL, double r) const {
    if (weighting_ == "inv_z2") return 1.0 / std::max(pL.z() * pL.z(), 1e-2);
    if (weighting_ == "inv_r2") return 1.0 / std::max(r * r, 1e-2);
    return 1.0;
  }

  /// Every voxel the band [pG - mu dir, pG + mu dir] passes through (Amanatides-Woo).
  void castBand(SemanticMap& map, const Eigen::Vector3d& pG, const Eigen::Vector3d& dir, double mu, double w, BlockIndexSet& changed) {
    const Eigen::Vector3d a = pG - mu * dir, b = pG + mu * dir;
    const double inv = 1.0 / voxel_;
    Eigen::Vector3i v = (a * inv).array().floor().cast<int>();
    const Eigen::Vector3i end = (b * inv).array().floor().cast<int>();
    Eigen::Vector3i step;
    Eigen::Vector3d t_max, t_delta;
    const double len = (b - a).norm();
    for (int k = 0; k < 3; ++k) {
      const double d = dir[k];
      step[k] = d > 0 ? 1 : (d < 0 ? -1 : 0);
      const double boundary = (v[k] + (d > 0 ? 1 : 0)) * voxel_;
      t_max[k] = d != 0 ? (boundary - a[k]) / d : std::numeric_limits<double>::infinity();
      t_delta[k] = d != 0 ? voxel_ / std::abs(d) : std::numeric_limits<double>::infinity();
    }
    SemanticMap::Block* block = nullptr;
    BlockIndex block_index = BlockIndex::Zero();
    for (int guard = 0; guard < 10000; ++guard) {
      const Eigen::Vector3d x = map.voxelCenter(v);
      const double phi = (pG - x).dot(dir);  // positive in front of the surface
      if (std::abs(phi) <= mu) {
        // Consecutive voxels of a band mostly share a block: look the block up only when
        // the ray crosses into another one.
        const BlockIndex bi = SemanticMap::blockOf(v);
        if (!block || bi != block_index) {
          if (map.find(bi) == nullptr && map.blockCount() >= budget_blocks_)
            throw DataError("semantic_tsdf", "the map would grow beyond memory_budget_mb (" + std::to_string(map.blockCount()) + " blocks of " +
                                                 std::to_string(sizeof(SemanticMap::Block)) + " bytes at voxel_size " + std::to_string(voxel_) +
                                                 " m): raise the budget or the voxel size");
          block = &map.allocate(bi);
          block_index = bi;
          changed.insert(bi);
        }
        const Eigen::Vector3i l = SemanticMap::localOf(v);
        SemanticVoxel& vox = block->at(l.x(), l.y(), l.z());
        fuse(vox.sdf, vox.weight, phi, w, mu, fusion_);
      }
      if (v == end) break;
      int k = t_max.x() < t_max.y() ? (t_max.x() < t_max.z() ? 0 : 2) : (t_max.y() < t_max.z() ? 1 : 2);
      if (t_max[k] > len + 1e-9) break;
      v[k] += step[k];
      t_max[k] += t_delta[k];
    }
  }

  /// Majority vote per voxel among this scan's labelled points, one increment eta(r) to the
  /// winner (times its mean mask score when use_scores), argmax as the voxel's label.
  void fuseLabels(SemanticMap& map) {
    for (auto& [vi, vote] : votes_) {
      std::uint16_t best = kNoLabel;
      int best_n = -1;
      for (const auto& [l, e] : vote.by_label)
        if (e.first > best_n) {
          best = l;
          best_n = e.first;
        }
      const double r = vote.by_label[best].second / best_n;
      double inc = lognormalIncrement(r, r0_, lmu_, lsigma_);
      if (use_scores_) inc *= vote.score_sum[best] / best_n;
      if (!(inc > 0)) continue;
      SemanticVoxel& v = map.voxelAllocating(vi);
      addToHistogram(v, best, static_cast<float>(inc));
    }
  }

  static void addToHistogram(SemanticVoxel& v, std::uint16_t label, float inc) {
    const auto units = static_cast<std::uint32_t>(std::lround(inc * SemanticVoxel::kHistScale));
    if (units == 0) return;
    int slot = -1, weakest = 0;
    for (int k = 0; k < kLabelSlots; ++k) {
      if (v.hist_label[static_cast<std::size_t>(k)] == label) slot = k;
      if (v.hist_count[static_cast<std::size_t>(k)] < v.hist_count[static_cast<std::size_t>(weakest)]) weakest = k;
    }
    if (slot < 0) {
      // Top-K: a new label takes the weakest slot if it outweighs it.
      if (v.hist_label[static_cast<std::size_t>(weakest)] != kNoLabel && v.hist_count[static_cast<std::size_t>(weakest)] >= units) return;
      slot = weakest;
      v.hist_label[static_cast<std::size_t>(slot)] = label;
      v.hist_count[static_cast<std::size_t>(slot)] = 0;
    }
    auto& c = v.hist_count[static_cast<std::size_t>(slot)];
    while (static_cast<std::uint32_t>(c) + units > 0xFFFF)  // halve all: the ratios stay
      for (auto& h : v.hist_count) h = static_cast<std::uint16_t>(h / 2);
    c = static_cast<std::uint16_t>(std::min<std::uint32_t>(0xFFFF, static_cast<std::uint32_t>(c) + units));
    int top = 0;
    for (int k = 1; k < kLabelSlots; ++k)
      if (v.hist_count[static_cast<std::size_t>(k)] > v.hist_count[static_cast<std::size_t>(top)]) top = k;
    // Unlabelled points never vote, so a label is never overwritten by "no label".
    v.label = v.hist_label[static_cast<std::size_t>(top)];
  }

  const ClassTable& classes_;
  double voxel_, mu0_, mu_min_, mu_max_, min_range_, max_range_, r0_, lmu_, lsigma_;
  bool semantics_, use_scores_;
  std::string weighting_;
  FusionParams fusion_;
  std::vector<double> edges_, mults_;
  std::unordered_map<VoxelIndex, Vote, VoxelHash> votes_;
  std::unordered_map<VoxelIndex, Bundle, VoxelHash> bundles_;
  bool merged_ = false;
  std::size_t budget_blocks_ = 0;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::real("voxel_size", 0.1, "voxel edge length [m]").range(0.005, 5),
          ParamSpec::boolean("semantics", true, "label-aware fusion; false: the geometry-only baseline"),
          ParamSpec::real("truncation_voxels", 3.0, "mu0, the base truncation, in voxels").range(0.5, 50),
          ParamSpec::real("truncation_min_voxels", 1.0, "mu_min in voxels").range(0.1, 50),
          ParamSpec::real("truncation_max_voxels", 6.0, "mu_max in voxels").range(0.1, 100),
          ParamSpec::realList("range_buckets", {10.0, 30.0}, "f_range bucket edges [m]").range(0, 10000),
          ParamSpec::realList("range_multipliers", {1.0, 1.2, 1.5}, "f_range per bucket (one more than edges)").range(0.01, 100),
          ParamSpec::text("weighting", "constant", "base weight: constant, inv_z2 (1/z^2 of the sensor z) or inv_r2 (1/range^2)")
              .oneOf({"constant", "inv_z2", "inv_r2"}),
          ParamSpec::boolean("drop_off", true, "eq. 4a: fade weights behind the surface"),
          ParamSpec::real("epsilon_voxels", 1.0, "drop-off starts epsilon behind the surface, in voxels").range(0, 50),
          ParamSpec::real("sparsity_gamma", 1.5, "eq. 4b: weight factor inside the band (1 = off)").range(0.1, 10),
          ParamSpec::real("max_weight", 255.0, "eq. 4c: weight cap").range(1, 1e9),
          ParamSpec::text("normalization", "standard", "eq. 4d: divide by the clamped weight (paper) or by w_v + w (standard)")
              .oneOf({"paper", "standard"}),
          ParamSpec::real("min_range", 0.3, "closer points are skipped [m]").range(0, 1000),
          ParamSpec::real("max_range", 100.0, "farther points are skipped [m]").range(0.1, 100000),
          ParamSpec::real("confidence_r0", 0.5, "eq. 2: short-range offset r0 [m]").range(0, 100),
          ParamSpec::real("confidence_mu", 1.5, "eq. 2: log-normal mu").range(-10, 10),
          ParamSpec::real("confidence_sigma", 1.0, "eq. 2: log-normal sigma").range(0.01, 10),
          ParamSpec::boolean("use_scores", true, "scale label increments by the mask scores"),
          ParamSpec::text("strategy", "simple", "simple: every point casts its band; merged: one band per voxel of points (Voxblox)")
              .oneOf({"simple", "merged"}),
          ParamSpec::real("memory_budget_mb", 8192, "the map may not grow beyond this; the run stops with an error and exports what exists [MiB]")
              .range(1, 1e7)};
}

}  // namespace

SEMESH_PLUGIN(SemanticTsdf, "semantic_tsdf", semesh::StageKind::Integrator,
              "label-aware TSDF fusion (dynamic truncation, histogram labels); semantics: false = geometry-only baseline", schema)
