// Uncertainty `uncertainty`: per-voxel semantic and geometric evidence (paper section 4),
// persistent scores by EMA, and the four-way breakdown of the surface at the end of a run.
//
// Scores are updated for the voxels this scan's points fell in (the surface the scan
// saw): each gets the evidence of eqs. e_conc, e_neigh, e_grad, e_curv, e_nchg (see
// evidence.hpp) and one EMA step per scan that hit it. The points themselves are kept
// only as per-voxel sufficient statistics (count, sum, sum of outer products) for e_curv,
// packed per block for the voxels points fell in (block_stats.hpp).
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "evidence.hpp"
#include "block_stats.hpp"
#include "gradient_memo.hpp"
#include "parameters.hpp"
#include "semesh/util/grouped_points.hpp"
#include "semesh/util/block_bucketing.hpp"
#include "semesh/errors.hpp"
#include "semesh/log.hpp"
#include "semesh/plugin.hpp"

namespace {

using namespace semesh;
using namespace semesh::unc;

/// The offsets within L1 distance 2 of a voxel, with the 6-neighbours' index in the
/// {+x, -x, +y, -y, +z, -z} order (-1 for the others).
struct StencilOffset {
  int dx, dy, dz, six;
};
const std::vector<StencilOffset> kStencil = [] {
  std::vector<StencilOffset> out;
  for (int dz = -2; dz <= 2; ++dz)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        if (std::abs(dx) + std::abs(dy) + std::abs(dz) > 2) continue;
        int six = -1;
        if (std::abs(dx) + std::abs(dy) + std::abs(dz) == 1) six = dx ? (dx > 0 ? 0 : 1) : dy ? (dy > 0 ? 2 : 3) : (dz > 0 ? 4 : 5);
        out.push_back({dx, dy, dz, six});
      }
  return out;
}();

class UncertaintyStage : public Uncertainty, public GroupedPointsSink {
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
    max_waiting_ = static_cast<std::size_t>(p.getInt("max_waiting_points"));
    grouped_points_ = p.getBool("grouped_points");
    defer_ = p.getBool("score_read_voxels_only");
    for (std::size_t k = 0; k < keep_after_steps_.size(); ++k) keep_after_steps_[k] = std::pow(1 - beta_, static_cast<double>(k));
    const auto threads = p.getInt("threads");
    arena_ = std::make_unique<tbb::task_arena>(threads > 0 ? static_cast<int>(threads) : tbb::task_arena::automatic);
  }

  bool takesGroupedPoints() const override { return grouped_points_; }

  /// The scan as the integrator grouped it (by block, then voxel): its points join the
  /// waiting ones as they are, one run per block.
  void observeGrouped(const GroupedScanPoints& scan) override {
    checkGrouping(scan);
    const auto base = static_cast<std::uint32_t>(waiting_.size());
    waiting_.insert(waiting_.end(), scan.points.begin(), scan.points.end());
    for (std::size_t g = 0; g < scan.blocks.size(); ++g)
      runs_.push_back(Run{scan.blocks[g], base + scan.starts[g], base + scan.starts[g + 1]});
  }

  /// Another integrator plugin may hand on groups that do not hold together; they are
  /// refused with what is wrong rather than read out of bounds (O(points), a few us).
  static void checkGrouping(const GroupedScanPoints& scan) {
    auto refuse = [](const std::string& what) {
      throw Error("uncertainty: the integrator's grouped points are malformed: " + what + " (a bug in the integrator plugin)");
    };
    if (scan.starts.size() != scan.blocks.size() + 1) refuse("starts has " + std::to_string(scan.starts.size()) + " entries for " +
                                                              std::to_string(scan.blocks.size()) + " blocks (one more expected)");
    if (scan.starts.front() != 0 || scan.starts.back() != scan.points.size())
      refuse("starts must run from 0 to the number of points (" + std::to_string(scan.points.size()) + ")");
    for (std::size_t g = 0; g < scan.blocks.size(); ++g)
      if (scan.starts[g] > scan.starts[g + 1]) refuse("starts decrease at group " + std::to_string(g));
    for (const GroupedScanPoints::Point& p : scan.points) {
      if (p.local >= BlockStats::kVoxels) refuse("a point's voxel index " + std::to_string(p.local) + " is outside a block");
      if (!p.offset.allFinite()) refuse("a point's offset is not finite");
    }
  }

  /// The scan, in the world frame, joins the points waiting to be grouped and folded (in
  /// parallel; points at NaN or at the origin, no return, stay NaN and are left out).
  void observe(const LabelledCloud& points_L, const Eigen::Isometry3d& T_W_L) override {
    const std::size_t first = world_W_.size(), n = points_L.size();
    world_W_.resize(first + n);
    scan_ends_.push_back(static_cast<std::uint32_t>(first + n));
    const Eigen::Matrix3f R = T_W_L.linear().cast<float>();
    const Eigen::Vector3f t = T_W_L.translation().cast<float>();
    // Points more than kFarthest from the world origin (a broken pose or return) would
    // overflow voxel indices: left out and counted, like those without a return.
    constexpr float kFarthest = 1e5f;
    std::atomic<std::int64_t> too_far{0};
    arena_->execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
        std::int64_t far_here = 0;
        for (std::size_t k = r.begin(); k != r.end(); ++k) {
          const Eigen::Vector3f p = points_L.points[k].getVector3fMap();
          Eigen::Vector3f w = Eigen::Vector3f::Constant(NAN);
          if (p.allFinite() && p.squaredNorm() > 0) {
            w = R * p + t;
            if (!(w.cwiseAbs().maxCoeff() <= kFarthest)) {
              w = Eigen::Vector3f::Constant(NAN);
              ++far_here;
            }
          }
          world_W_[first + k] = w;
        }
        too_far += far_here;
      });
    });
    if (too_far && report_) report_->count("uncertainty.points_too_far", too_far);
  }

  void update(SemanticMap& map, BlockIndexSet& changed) override {
    map_ = &map;
    const bool score = ++scans_since_update_ >= update_every_;
    if (score || waiting_.size() + world_W_.size() >= max_waiting_) {
      std::optional<StageTimer> timer;
      if (report_) timer.emplace(*report_, "uncertainty.fold_points");
      foldWaitingPoints(map);
    }
    if (!score) return;
    scans_since_update_ = 0;
    std::optional<StageTimer> timer;
    if (report_) timer.emplace(*report_, "uncertainty.score_voxels");
    scoreHitVoxels(map, map.voxelSize(), &changed);
  }

  /// The scans since the last scoring, scored now (their blocks into `changed`).
  void flush(SemanticMap& map, BlockIndexSet& changed) override {
    map_ = &map;
    scoreWhatWaits(&changed, true);
  }

 private:
  /// Points handed over by observe() grouped here as the integrator groups its own: scan
  /// by scan, by block (semesh/block_bucketing.hpp), each block's points a run.
  void groupWorldPoints(const SemanticMap& map) {
    std::uint32_t first = 0;
    for (const std::uint32_t end : scan_ends_) {
      arena_->execute([&] {
        buckets_.build(
            end - first,
            [&](std::size_t k) {
              const Eigen::Vector3f& w = world_W_[first + k];
              return std::isnan(w.x()) ? BlockBucketing::kNoVoxel : map.voxelIndexOf(w.cast<double>());
            },
            [&](std::size_t k, const VoxelIndex& v) {
              const Eigen::Vector3i l = SemanticMap::localOf(v);
              return GroupedScanPoints::Point{world_W_[first + k] - map.voxelCenter(v).cast<float>(),
                                              static_cast<std::uint16_t>(l.x() + 8 * (l.y() + 8 * l.z()))};
            },
            grouped_scratch_);
      });
      const auto base = static_cast<std::uint32_t>(waiting_.size());
      waiting_.insert(waiting_.end(), grouped_scratch_.begin(), grouped_scratch_.end());
      for (std::size_t g = 0; g < buckets_.blocks.size(); ++g)
        runs_.push_back(Run{buckets_.blocks[g], base + buckets_.start[g], base + buckets_.start[g + 1]});
      first = end;
    }
    world_W_.clear();
    scan_ends_.clear();
  }

  /// The waiting points into the per-voxel statistics; marks the voxels they hit and
  /// counts in how many scans. Folding waits for the scoring (or a full buffer) because a
  /// block's statistics are then fetched once for all the scans' points in it rather than
  /// once per scan: folding every scan was bound by one cache miss per distinct voxel and
  /// scan. The result is the same: every voxel's points are folded in scan order either
  /// way. The runs (one scan's points in one block) are put together block by block, in
  /// scan order, and each block's runs folded while its statistics are hot, blocks in
  /// parallel (a block's statistics belong to one of them).
  void foldWaitingPoints(const SemanticMap& map) {
    if (!world_W_.empty()) groupWorldPoints(map);
    // Runs bucketed by block (a counting sort, stable: each block's runs stay in scan
    // order). Not BlockBucketing: for a few thousand runs a scan its parallel chunks cost
    // more than one serial pass.
    run_table_.clear();
    bucket_stats_.clear();
    bucket_first_.assign(1, 0);
    run_bucket_.resize(runs_.size());
    for (std::size_t r = 0; r < runs_.size(); ++r) {
      bool fresh = false;
      const std::uint32_t b = run_table_.findOrAdd(runs_[r].block, static_cast<std::uint32_t>(bucket_stats_.size()), fresh);
      if (fresh) {
        BlockStatsTable::Entry& entry = stats_.at(runs_[r].block);
        if (!entry.listed) {
          entry.listed = true;
          hit_blocks_.push_back(runs_[r].block);
        }
        bucket_stats_.push_back(entry.stats);
        bucket_first_.push_back(0);
      }
      run_bucket_[r] = b;
      ++bucket_first_[b + 1];
    }
    for (std::size_t b = 1; b < bucket_first_.size(); ++b) bucket_first_[b] += bucket_first_[b - 1];
    bucket_fill_.assign(bucket_first_.begin(), bucket_first_.end() - 1);
    runs_by_bucket_.resize(runs_.size());
    for (std::size_t r = 0; r < runs_.size(); ++r) runs_by_bucket_[bucket_fill_[run_bucket_[r]]++] = static_cast<std::uint32_t>(r);
    arena_->execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, bucket_stats_.size(), 16), [&](const auto& range) {
        for (std::size_t b = range.begin(); b != range.end(); ++b) foldBlock(*bucket_stats_[b], bucket_first_[b], bucket_first_[b + 1]);
      });
    });
    waiting_.clear();
    runs_.clear();
  }

  /// One block's runs (runs_by_bucket_[first, last), in scan order) into its statistics.
  void foldBlock(BlockStats& stats, std::uint32_t first, std::uint32_t last) {
    // Each new voxel's statistics are a cache miss; they are asked for a few points early
    // (across runs) so that the misses overlap instead of queueing. Half of the 40-byte
    // entries straddle two cache lines: both are asked for.
    constexpr int kAhead = 8;
    std::uint32_t ahead_run = first, ahead_point = runs_[runs_by_bucket_[first]].begin;
    auto prefetchNext = [&] {
      while (ahead_run < last) {
        const Run& run = runs_[runs_by_bucket_[ahead_run]];
        if (ahead_point < run.end) {
          if (const char* entry = reinterpret_cast<const char*>(stats.find(waiting_[ahead_point].local))) {
            __builtin_prefetch(entry, 1);
            __builtin_prefetch(entry + sizeof(PointStats) - 1, 1);
          }  // else created at the end of the block's entries, in cache
          ++ahead_point;
          return;
        }
        if (++ahead_run < last) ahead_point = runs_[runs_by_bucket_[ahead_run]].begin;
      }
    };
    for (int k = 0; k < kAhead; ++k) prefetchNext();
    for (std::uint32_t r = first; r < last; ++r) {
      const Run& run = runs_[runs_by_bucket_[r]];
      std::array<std::uint64_t, BlockStats::kVoxels / 64> this_scan{};  // voxels this run (scan) hit so far
      for (std::uint32_t j = run.begin; j < run.end; ++j) {
        prefetchNext();
        const GroupedScanPoints::Point& point = waiting_[j];
        const int i = point.local;
        PointStats& ps = stats.touch(i);
        ps.add(point.offset);
        if (ps.n > max_points_) ps.halve();
        std::uint64_t& word = this_scan[static_cast<std::size_t>(i / 64)];
        if (!(word >> (i % 64) & 1u)) {
          word |= 1ull << (i % 64);
          std::uint8_t& scans = stats.scans_hit[static_cast<std::size_t>(i)];
          if (scans < 255) ++scans;
        }
        stats.markHit(i);
      }
    }
  }

  /// Evidence and one EMA step for every voxel hit since the last scoring, blocks in
  /// parallel (each writes only its own voxels' scores); the blocks scored go into
  /// `rescored` (the mesher's changed set: their vertices carry the scores).
  void scoreHitVoxels(SemanticMap& map, double vs, BlockIndexSet* rescored) {
    std::vector<BlockScoring> done(hit_blocks_.size());
    arena_->execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, hit_blocks_.size(), 4), [&](const auto& r) {
        for (std::size_t k = r.begin(); k != r.end(); ++k) done[k] = updateBlock(map, hit_blocks_[k], vs);
      });
    });
    std::int64_t scored = 0, deferred = 0;
    for (std::size_t k = 0; k < done.size(); ++k) {
      scored += done[k].scored;
      deferred += done[k].deferred;
      if (done[k].scored && rescored) rescored->insert(hit_blocks_[k]);
      BlockStatsTable::Entry& entry = *stats_.find(hit_blocks_[k]);
      if (done[k].deferred && !entry.deferred) {  // visited again at the end of the run (flush)
        entry.deferred = true;
        deferred_blocks_.push_back(hit_blocks_[k]);
      }
    }
    if (report_) {
      report_->count("uncertainty.voxel_updates", scored);
      if (deferred) report_->count("uncertainty.voxels_deferred", deferred);
    }
    hit_blocks_.clear();
  }

  /// Folds the waiting points and scores the voxels hit since the last scoring, and, at
  /// the end of a run, the voxels deferred earlier whose scores an output now reads.
  void scoreWhatWaits(BlockIndexSet* rescored, bool with_deferred) {
    if (!map_) return;
    if (!waiting_.empty() || !world_W_.empty()) foldWaitingPoints(*map_);
    if (with_deferred && !ended_) {  // once: after the end nothing can start to carry scores
      ended_ = true;
      for (const BlockIndex& b : deferred_blocks_) {
        BlockStatsTable::Entry& entry = *stats_.find(b);
        entry.deferred = false;
        if (!entry.listed && entry.stats->anyDeferred()) {
          entry.listed = true;
          hit_blocks_.push_back(b);
        }
      }
      deferred_blocks_.clear();
    }
    if (!hit_blocks_.empty()) scoreHitVoxels(*map_, map_->voxelSize(), rescored);
  }

 public:
  void finish() override {
    if (!map_) return;
    scoreWhatWaits(nullptr, true);  // the last scans' hits, when nobody called flush()
    if (!report_) return;
    report_->count("uncertainty.statistics_bytes", static_cast<std::int64_t>(stats_.bytes()));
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
  struct BlockScoring {
    std::int64_t scored = 0, deferred = 0;
  };

  /// Whether a voxel's scores reach an output: the four-way breakdown counts surface
  /// voxels (|phi| <= voxel / 2), and a mesh vertex takes its scores from the nearer end
  /// of the voxel edge the zero level crosses (marching_cubes: inside is phi < 0). Other
  /// hit voxels (behind or in front of the crossing, along grazing rays) are not scored
  /// until they are; their EMA steps wait (scans_hit).
  static bool carriesScores(float phi, const std::array<float, 6>& neighbour_phi, float half_voxel) {
    if (std::abs(phi) <= half_voxel) return true;
    for (float u : neighbour_phi)
      if ((u < 0) != (phi < 0) && std::abs(phi) <= std::abs(u)) return true;
    return false;
  }

  BlockScoring updateBlock(SemanticMap& map, const BlockIndex& index, double vs) {
    BlockStatsTable::Entry& entry = *stats_.find(index);
    BlockStats& hits = *entry.stats;
    // Missing neighbours are an all-unobserved block and empty statistics, so that the
    // per-voxel reads below need no null checks (and no branches on them).
    static const SemanticMap::Block kUnobserved{};
    static const BlockStats kNoPoints{};
    SemanticMap::Block* centre = map.find(index);
    const auto done = [&] {
      hits.hit_bits.fill(0);
      entry.listed = false;
    };
    if (!centre) {  // the block went: nothing to score or to wait for
      done();
      hits.deferred_bits.fill(0);
      hits.scans_hit.fill(0);
      return {};
    }
    const SemanticMap::Block* blocks[27];
    const BlockStats* stats[27];
    for (int s = 0; s < 27; ++s) {
      const BlockIndex n = index + BlockIndex(s % 3 - 1, s / 3 % 3 - 1, s / 9 - 1);
      const SemanticMap::Block* b = s == 13 ? centre : map.find(n);
      blocks[s] = b ? b : &kUnobserved;
      const BlockStatsTable::Entry* e = stats_.find(n);
      stats[s] = e ? e->stats : &kNoPoints;
    }
    // Coordinates relative to the 3x3x3 neighbourhood's corner: 0..23.
    auto voxel = [&](int x, int y, int z) -> const SemanticVoxel& {
      return blocks[(x >> 3) + 3 * ((y >> 3) + 3 * (z >> 3))]->voxels[static_cast<std::size_t>((x & 7) + 8 * ((y & 7) + 8 * (z & 7)))];
    };
    auto pointStats = [&](int x, int y, int z) -> const PointStats& {
      return stats[(x >> 3) + 3 * ((y >> 3) + 3 * (z >> 3))]->at((x & 7) + 8 * ((y & 7) + 8 * (z & 7)));
    };
    const int six[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    const double band = kappa_ * vs;
    BlockScoring result;
    const float half_voxel = static_cast<float>(vs / 2);
    // Gradients are asked for at the scored voxels and their 6-neighbours, mostly scored
    // voxels themselves on a surface sheet: each is computed once per block (the memo),
    // not once for every voxel that needs it (7 per voxel).
    thread_local GradientMemo memo;
    memo.clear();
    auto phi = [&](int x, int y, int z) {
      const SemanticVoxel& u = voxel(x, y, z);
      return u.weight > 0 ? u.sdf : NAN;  // NaN = unobserved
    };
    // Central differences at (x, y, z), one-sided next to unobserved voxels.
    const double inv_vs = 1.0 / vs, half_inv_vs = 0.5 / vs;
    auto gradientAt = [&](int x, int y, int z) -> const GradientMemo::Entry& {
      return memo.at(x, y, z, [&](GradientMemo::Entry& out) {
        const float c = phi(x, y, z);
        if (std::isnan(c)) return;
        const int d[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
        Eigen::Vector3d g;
        // Reciprocals, not divisions: a scored voxel needs about three gradients, and the
        // divisions were a good part of their cost.
        for (int k = 0; k < 3; ++k) {
          const float a = phi(x + d[k][0], y + d[k][1], z + d[k][2]), b = phi(x - d[k][0], y - d[k][1], z - d[k][2]);
          if (!std::isnan(a) && !std::isnan(b)) g[k] = (a - b) * half_inv_vs;
          else if (!std::isnan(a)) g[k] = (a - c) * inv_vs;
          else if (!std::isnan(b)) g[k] = (c - b) * inv_vs;
          else return;
        }
        out.norm = g.norm();
        out.valid = true;
        if (out.norm > 1e-9) out.unit = g * (1.0 / out.norm);
      });
    };
    std::array<std::uint16_t, 6> labels;
    // The map's voxels and the statistics around a hit voxel are usually not in cache
    // (each is scored once every update_every scans): while one voxel is scored, the
    // neighbourhood of the next hit voxel is fetched, so that the misses overlap with work.
    auto nextHit = [&](int from) {
      for (int j = from; j < SemanticMap::Block::kVoxels; ++j)
        if (hits.due(j)) return j;
      return SemanticMap::Block::kVoxels;
    };
    auto prefetchAround = [&](int j) {
      if (j >= SemanticMap::Block::kVoxels) return;
      const int px = 8 + (j & 7), py = 8 + ((j >> 3) & 7), pz = 8 + (j >> 6);
      for (const StencilOffset& o : kStencil) {
        const int qx = px + o.dx, qy = py + o.dy, qz = pz + o.dz;
        const int block = (qx >> 3) + 3 * ((qy >> 3) + 3 * (qz >> 3));
        const auto local = static_cast<std::size_t>((qx & 7) + 8 * ((qy & 7) + 8 * (qz & 7)));
        __builtin_prefetch(&blocks[block]->voxels[local]);
        if (o.six >= 0 || (o.dx == 0 && o.dy == 0 && o.dz == 0))
          if (const PointStats* ps = stats[block]->find(static_cast<int>(local))) __builtin_prefetch(ps);
      }
    };
    int next = nextHit(0);
    prefetchAround(next);
    while (next < SemanticMap::Block::kVoxels) {
      const int i = next;
      next = nextHit(i + 1);
      prefetchAround(next);
      const int x = 8 + (i & 7), y = 8 + ((i >> 3) & 7), z = 8 + (i >> 6);
      SemanticVoxel& v = centre->voxels[static_cast<std::size_t>(i)];
      std::uint8_t& scans = hits.scans_hit[static_cast<std::size_t>(i)];
      if (!(v.weight > 0)) {  // unobserved: no scores
        scans = 0;
        hits.setDeferred(i, false);
        continue;
      }
      std::array<float, 6> neighbour_phi;
      for (int k = 0; k < 6; ++k) {
        const SemanticVoxel& u = voxel(x + six[k][0], y + six[k][1], z + six[k][2]);
        labels[static_cast<std::size_t>(k)] = u.weight > 0 ? u.label : kNoLabel;
        neighbour_phi[static_cast<std::size_t>(k)] = u.sdf;  // 0 when unobserved: never across the crossing
      }
      const bool carries = !defer_ || carriesScores(v.sdf, neighbour_phi, half_voxel);
      hits.setDeferred(i, !carries);
      if (!carries) {
        ++result.deferred;
        continue;
      }
      // Semantic evidence.
      const double e_sem = semanticEvidence(labelDispersion(v), neighbourDisagreement(v.label, labels), w_);
      // Geometric evidence.
      double e_grad = 0, e_nchg = 0;
      const GradientMemo::Entry& g = gradientAt(x, y, z);
      if (g.valid) {
        e_grad = gradientExcess(g.norm, tau_grad_);
        if (g.norm > 1e-9) {
          std::array<Eigen::Vector3d, 6> normals;
          int count = 0;
          for (const auto& o : six) {
            const GradientMemo::Entry& gu = gradientAt(x + o[0], y + o[1], z + o[2]);
            if (gu.valid && gu.norm > 1e-9) normals[static_cast<std::size_t>(count++)] = gu.unit;
          }
          e_nchg = normalChange(g.unit, normals.begin(), normals.begin() + count);
        }
      }
      // The points in the voxel and its 6-neighbours.
      NeighbourhoodSums sums;  // voxels without points add zeros
      sums.add(pointStats(x, y, z));
      for (int k = 0; k < 6; ++k) sums.addShifted(pointStats(x + six[k][0], y + six[k][1], z + six[k][2]), k / 2, k % 2 ? -vs : vs);
      const double gate = bandGate(std::abs(v.sdf), band, alpha_, soft_);
      const double e_curv = gate * std::min(1.0, curvature_scale_ * curvatureRatio(sums.n, sums.sumVector(), sums.outerMatrix()));
      e_nchg *= gate;
      if (!soft_ && gate == 0) e_grad = 0;  // hard cut-off: no geometric evidence off the band
      const double e_geom = geometricEvidence(e_grad, e_curv, e_nchg, w_);
      // One EMA step for each scan that hit the voxel since the last scoring, all toward
      // the evidence of now: the same as scoring after every scan while the evidence
      // holds, so update_every trades how fresh the scores are, not where they settle.
      const double keep = keep_after_steps_[std::max<std::uint8_t>(1, scans)];
      scans = 0;
      v.s_sem = toScore(keep * v.semanticScore() + (1 - keep) * e_sem);
      v.s_geom = toScore(keep * v.geometricScore() + (1 - keep) * e_geom);
      ++result.scored;
    }
    done();
    return result;
  }

 private:
  static std::uint16_t toScore(double s) { return static_cast<std::uint16_t>(std::lround(std::clamp(s, 0.0, 1.0) * SemanticVoxel::kScoreScale)); }

  Weights w_;
  double tau_grad_, kappa_, alpha_, beta_, tau_sem_, tau_geom_;
  bool soft_ = true;
  float max_points_ = 1000;
  double curvature_scale_ = 3;
  int update_every_ = 1, scans_since_update_ = 0;
  std::array<double, 256> keep_after_steps_{};  ///< (1 - beta)^k: what k EMA steps keep of a score
  std::unique_ptr<tbb::task_arena> arena_;
  /// Points waiting to be folded, grouped: one run per scan and block, in scan order.
  /// observe()'s points wait in the world frame (and their scans' end offsets) until the
  /// fold groups them; observeGrouped()'s are grouped already. Folded early once there are
  /// max_waiting_ of them.
  struct Run {
    BlockIndex block;
    std::uint32_t begin, end;  ///< in waiting_
  };
  bool grouped_points_ = true;
  std::size_t max_waiting_ = std::size_t{1} << 21;
  std::vector<GroupedScanPoints::Point> waiting_;
  std::vector<Run> runs_;
  std::vector<Eigen::Vector3f> world_W_;
  std::vector<std::uint32_t> scan_ends_;
  // Scratch of the grouping and the fold, kept to reuse its memory.
  BlockBucketing buckets_;
  std::vector<GroupedScanPoints::Point> grouped_scratch_;
  ScanBlockBuckets run_table_;
  std::vector<BlockStats*> bucket_stats_;
  std::vector<std::uint32_t> bucket_first_, bucket_fill_, run_bucket_, runs_by_bucket_;
  BlockStatsTable stats_;
  std::vector<BlockIndex> hit_blocks_;
  std::vector<BlockIndex> deferred_blocks_;  ///< blocks that may hold deferred voxels
  bool defer_ = true;                        ///< score_read_voxels_only
  bool ended_ = false;                       ///< the end-of-run scoring (flush) is done
  SemanticMap* map_ = nullptr;
};

}  // namespace

SEMESH_PLUGIN(UncertaintyStage, "uncertainty", semesh::StageKind::Uncertainty,
              "per-voxel semantic and geometric uncertainty (EMA scores s_sem, s_geom) and the four-way breakdown",
              semesh::unc::parameterSchema)
