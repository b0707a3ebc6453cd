// Uncertainty `uncertainty`: per-voxel semantic and geometric evidence (paper section 4),
// persistent scores by EMA, and the four-way breakdown of the surface at the end of a run.
//
// Scores are updated for the voxels this scan's points fell in (the surface the scan
// saw): each gets the evidence of eqs. e_conc, e_neigh, e_grad, e_curv, e_nchg (see
// evidence.hpp) and one EMA step. The points themselves are kept only as per-voxel
// sufficient statistics (count, sum, sum of outer products) for e_curv, in a table of
// the voxels points fell in (voxel_stats_table.hpp).
#include <cstdio>
#include <memory>
#include <sstream>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "evidence.hpp"
#include "voxel_stats_table.hpp"
#include "semesh/log.hpp"
#include "semesh/plugin.hpp"

namespace {

using namespace semesh;
using namespace semesh::unc;

struct BlockHash {
  std::size_t operator()(const BlockIndex& b) const noexcept { return BlockIndexHash{}(b); }
};

/// Which voxels of a block points fell in since the last scoring.
struct HitMask {
  std::array<std::uint64_t, SemanticMap::Block::kVoxels / 64> bits{};
  bool any() const {
    for (std::uint64_t w : bits)
      if (w) return true;
    return false;
  }
};

class UncertaintyStage : public Uncertainty {
 public:
  explicit UncertaintyStage(const StageInit& init) {
    const ParamSet& p = init.params;
    w_.conc = p.getDouble("w_conc");
    w_.neigh = p.getDouble("w_neigh");
    w_.grad = p.getDouble("w_grad");
    w_.curv = p.getDouble("w_curv");
    w_.nchg = p.getDouble("w_nchg");
    if (!(w_.conc + w_.neigh > 0)) throw p.error("w_conc", "w_conc + w_neigh must be positive");
    if (!(w_.grad + w_.curv + w_.nchg > 0)) throw p.error("w_grad", "w_grad + w_curv + w_nchg must be positive");
    tau_grad_ = p.getDouble("tau_grad");
    kappa_ = p.getDouble("kappa");
    alpha_ = p.getDouble("alpha");
    soft_ = p.getBool("soft_gating");
    beta_ = p.getDouble("beta");
    tau_sem_ = p.getDouble("tau_sem");
    tau_geom_ = p.getDouble("tau_geom");
    max_points_ = static_cast<float>(p.getDouble("max_points_per_voxel"));
    curvature_scale_ = p.getDouble("curvature_scale");
    update_every_ = static_cast<int>(p.getInt("update_every"));
    const auto threads = p.getInt("threads");
    arena_ = std::make_unique<tbb::task_arena>(threads > 0 ? static_cast<int>(threads) : tbb::task_arena::automatic);
  }

  void observe(const LabelledCloud& points_L, const Eigen::Isometry3d& T_W_L) override {
    points_W_.clear();
    points_W_.reserve(points_L.size());
    const Eigen::Matrix3f R = T_W_L.linear().cast<float>();
    const Eigen::Vector3f t = T_W_L.translation().cast<float>();
    for (const auto& q : points_L.points) {
      const Eigen::Vector3f p = q.getVector3fMap();
      if (p.allFinite() && p.squaredNorm() > 0) points_W_.push_back(R * p + t);
    }
  }

  void update(SemanticMap& map, const BlockIndexSet& /*changed*/) override {
    map_ = &map;
    const double vs = map.voxelSize();
    accumulate(map);
    if (++scans_since_update_ < update_every_) return;  // hits accumulate until then
    scans_since_update_ = 0;
    scoreHitVoxels(map, vs);
  }

 private:
  /// The scan's points into the per-voxel statistics; marks the voxels they hit.
  void accumulate(const SemanticMap& map) {
    HitMask* current = nullptr;
    BlockIndex current_index(INT32_MIN, INT32_MIN, INT32_MIN);
    PointStats* last_stats = nullptr;
    VoxelIndex last_voxel(INT32_MIN, INT32_MIN, INT32_MIN);
    for (const Eigen::Vector3f& p : points_W_) {
      const VoxelIndex v = map.voxelIndexOf(p.cast<double>());
      // Neighbouring returns of a ring often share a voxel: skip the table lookup then.
      // (The table only grows between scans' lookups of one voxel, never within a run of
      // one voxel, so the pointer stays valid until the next lookup.)
      if (v != last_voxel || !last_stats) {
        last_stats = &stats_.at(v);
        last_voxel = v;
      }
      PointStats& s = *last_stats;
      s.add(p - map.voxelCenter(v).cast<float>());
      if (s.n > max_points_) s.halve();
      const BlockIndex b = SemanticMap::blockOf(v);
      if (b != current_index) {
        auto& slot = hits_[b];
        if (!slot.any()) hit_blocks_.push_back(b);
        current = &slot;
        current_index = b;
      }
      const Eigen::Vector3i l = SemanticMap::localOf(v);
      const int i = l.x() + 8 * (l.y() + 8 * l.z());
      current->bits[static_cast<std::size_t>(i / 64)] |= 1ull << (i % 64);
    }
  }

  /// Evidence and one EMA step for every voxel hit since the last scoring, blocks in
  /// parallel (each writes only its own voxels' scores).
  void scoreHitVoxels(SemanticMap& map, double vs) {
    std::vector<std::int64_t> updated(hit_blocks_.size(), 0);
    arena_->execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, hit_blocks_.size(), 4), [&](const auto& r) {
        for (std::size_t k = r.begin(); k != r.end(); ++k) updated[k] = updateBlock(map, hit_blocks_[k], vs);
      });
    });
    std::int64_t total = 0;
    for (std::int64_t u : updated) total += u;
    if (report_) report_->count("uncertainty.voxel_updates", total);
    hit_blocks_.clear();
  }

 public:
  void finish() override {
    if (!map_) return;
    if (scans_since_update_ > 0) scoreHitVoxels(*map_, map_->voxelSize());  // the last scans' hits
    if (!report_) return;
    // The four-way breakdown over the surface voxels (observed, |phi| <= voxel / 2).
    std::array<std::int64_t, 4> counts{};
    const float half = static_cast<float>(map_->voxelSize() / 2);
    map_->forEachBlock([&](const SemanticMap::Block& b) {
      for (const SemanticVoxel& v : b.voxels)
        if (v.weight > 0 && std::abs(v.sdf) <= half)
          ++counts[static_cast<std::size_t>(categoryOf(v.semanticScore(), v.geometricScore(), tau_sem_, tau_geom_))];
    });
    const std::int64_t all = counts[0] + counts[1] + counts[2] + counts[3];
    const char* names[4] = {"certain", "semantic only", "geometric only", "both"};
    nlohmann::json j = {{"samples", "surface voxels (observed, |phi| <= voxel/2)"}, {"surface_voxels", all},
                        {"tau_sem", tau_sem_}, {"tau_geom", tau_geom_}};
    std::ostringstream table;
    table << "uncertainty over " << all << " surface voxels (tau_sem " << tau_sem_ << ", tau_geom " << tau_geom_ << "):\n"
          << "  category          voxels      share\n";
    for (int c = 0; c < 4; ++c) {
      const double share = all ? 100.0 * static_cast<double>(counts[static_cast<std::size_t>(c)]) / static_cast<double>(all) : 0.0;
      j["categories"][names[c]] = {{"voxels", counts[static_cast<std::size_t>(c)]}, {"percent", share}};
      char line[96];
      std::snprintf(line, sizeof line, "  %-16s %8lld %9.2f %%\n", names[c], static_cast<long long>(counts[static_cast<std::size_t>(c)]), share);
      table << line;
    }
    report_->setSection("uncertainty", j);
    logInfo(table.str());
  }

 private:
  std::int64_t updateBlock(SemanticMap& map, const BlockIndex& index, double vs) {
    HitMask& hits = hits_.at(index);
    SemanticMap::Block* blocks[27];
    for (int s = 0; s < 27; ++s) blocks[s] = map.find(index + BlockIndex(s % 3 - 1, s / 3 % 3 - 1, s / 9 - 1));
    if (!blocks[13]) {
      hits.bits.fill(0);
      return 0;
    }
    // Coordinates relative to the 3x3x3 neighbourhood's corner: 0..23.
    auto voxel = [&](int x, int y, int z) -> const SemanticVoxel* {
      const SemanticMap::Block* b = blocks[(x >> 3) + 3 * ((y >> 3) + 3 * (z >> 3))];
      return b ? &b->voxels[static_cast<std::size_t>((x & 7) + 8 * ((y & 7) + 8 * (z & 7)))] : nullptr;
    };
    const int six[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    const double band = kappa_ * vs;
    const Eigen::Vector3i origin = (index.array() - 1).matrix() * 8;
    std::int64_t updated = 0;
    // The signed distances within L1 distance 2 of the voxel: all its and its
    // 6-neighbours' central differences need. NaN = unobserved.
    float stencil[5][5][5];
    for (int i = 0; i < SemanticMap::Block::kVoxels; ++i) {
      if (!((hits.bits[static_cast<std::size_t>(i / 64)] >> (i % 64)) & 1u)) continue;
      const int x = 8 + (i & 7), y = 8 + ((i >> 3) & 7), z = 8 + (i >> 6);
      SemanticVoxel& v = blocks[13]->voxels[static_cast<std::size_t>(i)];
      if (!(v.weight > 0)) continue;
      for (int dz = -2; dz <= 2; ++dz)
        for (int dy = -2; dy <= 2; ++dy)
          for (int dx = -2; dx <= 2; ++dx) {
            float& out = stencil[dz + 2][dy + 2][dx + 2];
            out = NAN;
            if (std::abs(dx) + std::abs(dy) + std::abs(dz) > 2) continue;
            const SemanticVoxel* u = voxel(x + dx, y + dy, z + dz);
            if (u && u->weight > 0) out = u->sdf;
          }
      auto at = [&](int dx, int dy, int dz) { return stencil[dz + 2][dy + 2][dx + 2]; };
      // Central differences at offset o (|o|_1 <= 1), one-sided next to unobserved voxels.
      auto gradient = [&](int ox, int oy, int oz, Eigen::Vector3d& g) {
        const float c = at(ox, oy, oz);
        if (std::isnan(c)) return false;
        const int d[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
        for (int k = 0; k < 3; ++k) {
          const float a = at(ox + d[k][0], oy + d[k][1], oz + d[k][2]), b = at(ox - d[k][0], oy - d[k][1], oz - d[k][2]);
          if (!std::isnan(a) && !std::isnan(b)) g[k] = (a - b) / (2 * vs);
          else if (!std::isnan(a)) g[k] = (a - c) / vs;
          else if (!std::isnan(b)) g[k] = (c - b) / vs;
          else return false;
        }
        return true;
      };
      // Semantic evidence.
      std::array<std::uint16_t, 6> labels;
      for (int k = 0; k < 6; ++k) {
        const SemanticVoxel* u = voxel(x + six[k][0], y + six[k][1], z + six[k][2]);
        labels[static_cast<std::size_t>(k)] = u && u->weight > 0 ? u->label : kNoLabel;
      }
      const double e_sem = semanticEvidence(labelDispersion(v), neighbourDisagreement(v.label, labels), w_);
      // Geometric evidence.
      Eigen::Vector3d g;
      double e_grad = 0, e_nchg = 0;
      if (gradient(0, 0, 0, g)) {
        const double norm = g.norm();
        e_grad = gradientExcess(norm, tau_grad_);
        if (norm > 1e-9) {
          std::array<Eigen::Vector3d, 6> normals;
          int count = 0;
          Eigen::Vector3d gu;
          for (const auto& o : six)
            if (gradient(o[0], o[1], o[2], gu) && gu.norm() > 1e-9) normals[static_cast<std::size_t>(count++)] = gu.normalized();
          e_nchg = normalChange(g / norm, normals.begin(), normals.begin() + count);
        }
      }
      // The points in the voxel and its 6-neighbours.
      double n = 0;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
      const Eigen::Vector3i gv = origin + Eigen::Vector3i(x, y, z);
      if (const PointStats* ps = stats_.find(gv)) accumulateShifted(*ps, Eigen::Vector3d::Zero(), n, sum, outer);
      for (const auto& o : six)
        if (const PointStats* ps = stats_.find(gv + Eigen::Vector3i(o[0], o[1], o[2])))
          accumulateShifted(*ps, Eigen::Vector3d(o[0], o[1], o[2]) * vs, n, sum, outer);
      const double gate = bandGate(std::abs(v.sdf), band, alpha_, soft_);
      const double e_curv = gate * std::min(1.0, curvature_scale_ * curvatureRatio(n, sum, outer));
      e_nchg *= gate;
      if (!soft_ && gate == 0) e_grad = 0;  // hard cut-off: no geometric evidence off the band
      const double e_geom = geometricEvidence(e_grad, e_curv, e_nchg, w_);
      v.s_sem = toScore(ema(v.semanticScore(), e_sem, beta_));
      v.s_geom = toScore(ema(v.geometricScore(), e_geom, beta_));
      ++updated;
    }
    hits.bits.fill(0);
    return updated;
  }

 private:
  static std::uint16_t toScore(double s) { return static_cast<std::uint16_t>(std::lround(std::clamp(s, 0.0, 1.0) * SemanticVoxel::kScoreScale)); }

  Weights w_;
  double tau_grad_, kappa_, alpha_, beta_, tau_sem_, tau_geom_;
  bool soft_ = true;
  float max_points_ = 1000;
  double curvature_scale_ = 3;
  int update_every_ = 1, scans_since_update_ = 0;
  std::unique_ptr<tbb::task_arena> arena_;
  std::vector<Eigen::Vector3f> points_W_;
  VoxelStatsTable stats_;
  std::unordered_map<BlockIndex, HitMask, BlockHash> hits_;
  std::vector<BlockIndex> hit_blocks_;
  SemanticMap* map_ = nullptr;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::real("w_conc", 1.0, "weight of e_conc (label dispersion) in e_sem").range(0, 100),
          ParamSpec::real("w_neigh", 1.0, "weight of e_neigh (a 6-neighbour with another label) in e_sem").range(0, 100),
          ParamSpec::real("w_grad", 1.0, "weight of the masked e_grad in e_geom").range(0, 100),
          ParamSpec::real("w_curv", 1.0, "weight of e_curv (lambda_min / trace of the local point covariance) in e_geom").range(0, 100),
          ParamSpec::real("w_nchg", 1.0, "weight of e_nchg (normal change to the 6-neighbours) in e_geom").range(0, 100),
          ParamSpec::real("tau_grad", 0.5, "e_grad = clip((|grad phi| - 1) / tau_grad)").range(1e-3, 100),
          ParamSpec::real("kappa", 3.0, "surface band b = kappa * voxel size").range(0.1, 100),
          ParamSpec::real("alpha", 0.1, "soft gating floor: g(d) = clip(1 - d/b, alpha, 1)").range(0, 1),
          ParamSpec::boolean("soft_gating", true, "false: geometric evidence is 0 beyond the band"),
          ParamSpec::real("beta", 0.2, "EMA factor: s <- (1 - beta) s + beta e").range(1e-3, 1),
          ParamSpec::real("tau_sem", 0.5, "semantic flag threshold on s_sem").range(0, 1),
          ParamSpec::real("tau_geom", 0.5, "geometric flag threshold on s_geom").range(0, 1),
          ParamSpec::real("curvature_scale", 3.0,
                          "e_curv = min(1, scale * lambda_min / trace): lambda_min / trace is at most 1/3, 3 maps it onto [0, 1]")
              .range(0.01, 100),
          ParamSpec::integer("update_every", 10, "score every N scans the voxels hit since the last time (one EMA step each)").range(1, 100000),
          ParamSpec::real("max_points_per_voxel", 1000, "point statistics are halved beyond this count (forgetting)").range(10, 1e9),
          ParamSpec::integer("threads", 0, "worker threads (0: all cores)").range(0, 1024)};
}

}  // namespace

SEMESH_PLUGIN(UncertaintyStage, "uncertainty", semesh::StageKind::Uncertainty,
              "per-voxel semantic and geometric uncertainty (EMA scores s_sem, s_geom) and the four-way breakdown", schema)
