// Integrator `semantic_tsdf`: label-aware TSDF fusion on the voxel-block map (paper eqs.
// 2-4). With `semantics: false` the same code path is the geometry-only baseline (fixed
// truncation, no label state).
//
// One scan runs in phases (see scan_partition.hpp for why this is deterministic):
//   1. prepare points (parallel): world hit, ray, range, weight, hit voxel;
//   2. group them by hit block; look up the hit blocks that exist;
//   3. per hit block (parallel): truncation from the voxel's label, the blocks the bands
//      reach, the map instance already at each hit;
//   4. segment -> map instance assignment (serial, small), side by side with
//   5. allocate missing blocks (serial; the memory budget is checked before any);
//   6. colour by colour, hit blocks in parallel: cast bands, fuse label votes;
//   7. bookkeeping: changed blocks, unused new blocks freed, instance merges and fragment
//      folding (map_instances.hpp), carving.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>

#include "band_caster.hpp"
#include "fusion_rules.hpp"
#include "label_histogram.hpp"
#include "label_islands.hpp"
#include "map_instances.hpp"
#include "memory_budget.hpp"
#include "parameters.hpp"
#include "phase_clock.hpp"
#include "reference_integration.hpp"
#include "scan_partition.hpp"
#include "segment_vetting.hpp"
#include "space_carver.hpp"
#include "semesh/util/grouped_points.hpp"
#include "semesh/plugin.hpp"

namespace {

using namespace semesh;
using namespace semesh::tsdf;

enum class Strategy { Simple, Merged, Fast, Reference };

class SemanticTsdf : public Integrator, public GroupedPointsSource {
 public:
  explicit SemanticTsdf(const StageInit& init) : classes_(init.classes) {
    const ParamSet& p = init.params;
    voxel_ = init.voxel_size;
    mu0_ = p.getDouble("truncation_voxels") * voxel_;
    mu_min_ = p.getDouble("truncation_min_voxels") * voxel_;
    mu_max_ = p.getDouble("truncation_max_voxels") * voxel_;
    if (mu_min_ > mu_max_) throw p.error("truncation_min_voxels", "is larger than truncation_max_voxels");
    semantics_ = p.getBool("semantics");
    dynamic_ = p.getBool("dynamic_truncation");
    const std::string weighting = p.getString("weighting");
    weighting_ = weighting == "inv_z2" ? 1 : (weighting == "inv_r2" ? 2 : 0);
    rules_.epsilon = p.getDouble("epsilon_voxels") * voxel_;
    rules_.gamma = p.getDouble("sparsity_gamma");
    rules_.w_max = p.getDouble("max_weight");
    rules_.drop_off = p.getBool("drop_off");
    rules_.sparsity = rules_.gamma != 1.0;
    rules_.normalization = p.getString("normalization") == "paper" ? Normalization::Paper : Normalization::Standard;
    rules_without_drop_off_ = rules_;
    rules_without_drop_off_.drop_off = false;
    min_range_ = p.getDouble("min_range");
    max_range_ = p.getDouble("max_range");
    edges_ = p.getDoubleList("range_buckets");
    mults_ = p.getDoubleList("range_multipliers");
    if (mults_.size() != edges_.size() + 1)
      throw p.error("range_multipliers", "needs one more entry than range_buckets (" + std::to_string(edges_.size() + 1) + ")");
    confidence_ = ConfidenceTable(p.getDouble("confidence_r0"), p.getDouble("confidence_mu"), p.getDouble("confidence_sigma"));
    use_scores_ = p.getBool("use_scores");
    const std::string strategy = p.getString("strategy");
    strategy_ = strategy == "merged" ? Strategy::Merged
              : strategy == "fast"     ? Strategy::Fast
              : strategy == "reference" ? Strategy::Reference
                                        : Strategy::Simple;
    fast_rays_ = static_cast<int>(p.getInt("fast_rays_per_voxel"));
    carving_ = p.getBool("space_carving");
    const InstanceParams ip = instanceParams(p, semantics_);
    const FragmentParams fp = fragmentParams(p, ip.assign);
    instance_band_ = p.getDouble("instance_band_voxels") * voxel_;
    budget_mb_ = p.getDouble("memory_budget_mb");
    budget_where_ = p.where("memory_budget_mb");
    budget_auto_ = budget_mb_ == 0;
    if (budget_auto_) budget_mb_ = tsdf::automaticBudgetMib(sizeof(SemanticMap::Block));
    budget_blocks_ = static_cast<std::size_t>(budget_mb_ * 1024 * 1024 / sizeof(SemanticMap::Block));
    const auto threads = p.getInt("threads");
    arena_ = std::make_unique<tbb::task_arena>(threads > 0 ? static_cast<int>(threads) : tbb::task_arena::automatic);
    lookups_ = classLookups(classes_, p);
    instances_ = MapInstances(ip, fp, instance_band_, lookups_.instanced);
    vetting_ = SegmentVetting(vettingParams(p, semantics_));
    consolidation_ = consolidationParams(p, fp);
    settings_ = TsdfSettings{voxel_, mu0_, mu_min_, mu_max_, min_range_, max_range_, semantics_, dynamic_, use_scores_, weighting_,
                             rules_, rules_without_drop_off_, edges_, mults_, confidence_, lookups_.f_label, lookups_.drop_off,
                             lookups_.label_rule, lookups_.facing};
    fine_ = FineLevel(fineLevelParams(p, classes_, semantics_, budget_blocks_), settings_);
  }

  /// Refuses, before the first scan, a budget the machine cannot give (see memory_budget.hpp).
  void start(RunReport& report) override {
    Integrator::start(report);
    tsdf::checkMemoryBudget(budget_mb_, budget_auto_, sizeof(SemanticMap::Block), budget_where_, report_);
  }

  void mapLoaded(const SemanticMap& map) override { instances_.mapLoaded(map); }

  /// The fragments still standing are folded into their objects before the last mesh.
  void flush(SemanticMap& map, BlockIndexSet& changed) override {
    // In the stage's arena, so that the merges' rewrites keep to `threads` too.
    if (!semantics_ || strategy_ == Strategy::Reference) return;
    arena_->execute([&] {
      PhaseClock clock(report_);
      instances_.flush(map, changed, report_);
      // Then the remainder, the specks and the segments too small for their class.
      consolidateLabels(map, voxel_, consolidation_, lookups_.label_rule, lookups_.instanced, changed, report_);
      clock.lap("integrator.final_consolidation");
    });
  }

  void integrate(const LabelledCloud& pts, const Eigen::Isometry3d& T_W_L, SemanticMap& map, BlockIndexSet& changed) override {
    if (std::abs(map.voxelSize() - voxel_) > 1e-9 * voxel_)
      throw Error("semantic_tsdf was set up for " + std::to_string(voxel_) + " m voxels and handed a map of " +
                  std::to_string(map.voxelSize()) + " m ones");
    if (strategy_ == Strategy::Reference) {
      PhaseClock clock(report_);
      ReferenceIntegration(settings_).integrate(pts, T_W_L, map, changed, report_);
      clock.lap("integrator.reference");
    } else {
      arena_->execute([&] { integrateScan(pts, T_W_L, map, changed); });
    }
    if (fine_.enabled()) arena_->execute([&] { fine_.integrate(pts, T_W_L, map, changed, report_); });  // fine_level.hpp
  }

  /// The points are grouped by hit block and sorted by hit voxel for planning anyway:
  /// copying them out as offsets costs a 16-byte write per point in the plan phase.
  bool keepGroupedPoints() override {
    if (strategy_ == Strategy::Reference) return false;  // it does not group its points
    keep_grouped_ = true;
    return true;
  }
  const GroupedScanPoints* groupedPoints() const override { return keep_grouped_ ? &grouped_ : nullptr; }

 private:
  void integrateScan(const LabelledCloud& pts, const Eigen::Isometry3d& T_W_L, SemanticMap& map, BlockIndexSet& changed) {
    origin_ = T_W_L.translation();
    // Each phase's time goes to report.json (stage_seconds "integrator.<phase>").
    PhaseClock clock(report_);
    prepare(pts, T_W_L, map);
    clock.lap("integrator.prepare");
    partition_.build(hit_voxel_);
    if (keep_grouped_) partition_.layOutGroups(grouped_);  // the points follow in planGroup
    clock.lap("integrator.partition");
    // Software-pipelined by one group: the next group is sorted and its hit voxels asked
    // for before this one is planned, because planning reads each hit voxel's label and
    // most are not in cache (they were last touched scans ago).
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, partition_.groups.size(), 8), [&](const auto& range) {
      if (range.empty()) return;
      sortGroup(map, partition_.groups[range.begin()]);
      for (std::size_t gi = range.begin(); gi != range.end(); ++gi) {
        if (gi + 1 != range.end()) sortGroup(map, partition_.groups[gi + 1]);
        planGroup(partition_.groups[gi]);
      }
    });
    clock.lap("integrator.plan");
    // Phases 4 and 5 share no data (segments and points' instances; blocks and their
    // neighbourhoods), and both are mostly serial: run side by side, on two cores they
    // cost the longer of the two instead of both.
    std::vector<Pending> pending;
    tbb::parallel_invoke([&] { if (semantics_) vetAndAssignSegments(); }, [&] { pending = allocateBlocks(map); });
    clock.lap("integrator.instances_and_allocate");
    for (const auto& colour : partition_.by_colour)
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, colour.size(), 1), [&](const auto& range) {
        for (std::size_t k = range.begin(); k != range.end(); ++k) {
          // The next hit block's points are read in hit-voxel order, each a cache miss of
          // its own: asked for now, they arrive while this block is cast.
          if (k + 1 < colour.size()) prefetchPoints(partition_.groups[colour[k + 1]]);
          castGroup(partition_.groups[colour[k]]);
        }
      });
    clock.lap("integrator.cast");
    finishScan(map, changed, pending);
    if (semantics_) instances_.afterScan(map, changed, report_);
    clock.lap("integrator.finish");
    if (carving_ && !origin_inside_) {
      const std::int64_t updates = carveFreeSpace(map, prepared_, origin_, rules_, changed);
      if (report_) report_->count("integrator.carving_updates", updates);
    }
    clock.lap("integrator.carve");
  }

  // Phase 1: every input point, in parallel, into prepared_ (same index).
  void prepare(const LabelledCloud& pts, const Eigen::Isometry3d& T_W_L, const SemanticMap& map) {
    prepared_.resize(pts.size());
    segment_key_.resize(pts.size());
    mask_segment_.resize(pts.size());
    opinion_.resize(pts.size());
    seen_instance_.resize(pts.size());
    segment_of_.resize(pts.size());
    hit_voxel_.resize(pts.size());
    const Eigen::Matrix3d R = T_W_L.linear();
    const Eigen::Vector3d t = T_W_L.translation();
    const double inv = 1.0 / voxel_;
    // The skips are counted in the same pass, sparing a second, serial pass over the
    // 100-byte prepared points.
    std::atomic<std::int64_t> skipped{0}, unknown{0}, bad_scores{0}, against_facing{0};
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pts.size(), 2048), [&](const auto& range) {
      std::int64_t skipped_here = 0, unknown_here = 0, bad_scores_here = 0, against_facing_here = 0;
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        const LabelledPoint& q = pts.points[i];
        PreparedPoint& P = prepared_[i];
        const Eigen::Vector3d pL(q.x, q.y, q.z);
        const double r = pL.norm();
        P.valid = r >= min_range_ && r <= max_range_;  // false for NaN too
        P.carve = P.cast = false;
        segment_key_[i] = 0;
        mask_segment_[i] = 0;
        opinion_[i] = MapOpinion::None;
        seen_instance_[i] = 0;
        segment_of_[i] = 0;
        if (!P.valid) {
          hit_voxel_[i] = BlockBucketing::kNoVoxel;
          ++skipped_here;
          continue;
        }
        P.dir = R * (pL / r);
        P.p = R * pL + t;
        P.range = static_cast<float>(r);
        P.weight = static_cast<float>(observationWeight(weighting_, pL.z(), r));
        P.label = semantics_ ? q.label : kNoLabel;
        if (lookups_.facing.contradicts(P.label, P.p, t)) {
          P.label = kNoLabel;
          ++against_facing_here;
        }
        // A mask score is a probability; another scale (percent, logits) or NaN is clamped
        // into [0, 1] (NaN to 0) and counted, rather than trusted as a vote's weight.
        const float c = q.confidence;
        const bool score_ok = c >= 0.0f && c <= 1.0f;
        P.score = clampedScore(c);
        if (!score_ok && P.label != kNoLabel) ++bad_scores_here;
        if (P.label != kNoLabel && !lookups_.known[P.label]) ++unknown_here;  // open class table: fused, counted
        // A segment is a thing class and a mask instance (none without either).
        if (P.label != kNoLabel && q.instance != 0) {
          mask_segment_[i] = (static_cast<std::uint64_t>(P.label) << 32) | q.instance;
          if (lookups_.instanced[P.label]) segment_key_[i] = mask_segment_[i];
        }
        P.instance = 0;
        P.voxel = (P.p * inv).array().floor().cast<int>();
        P.local = localVoxelIndex(P.voxel.x(), P.voxel.y(), P.voxel.z());
        hit_voxel_[i] = P.voxel;
      }
      skipped += skipped_here;
      unknown += unknown_here;
      bad_scores += bad_scores_here;
      against_facing += against_facing_here;
    });
    if (skipped && report_) report_->count("integrator.points_out_of_range", skipped);
    if (unknown && report_) report_->count("integrator.labels_outside_class_table", unknown);
    if (bad_scores && report_) report_->count("integrator.mask_scores_outside_0_1", bad_scores);
    if (against_facing && report_) report_->count("integrator.labels_against_facing", against_facing);
    const SemanticVoxel* at_origin = map.voxel(map.voxelIndexOf(origin_));
    origin_inside_ = at_origin && at_origin->weight > 0 && at_origin->sdf < 0;
    if (origin_inside_ && report_) {
      report_->count("integrator.scans_with_origin_behind_a_surface");
      report_->warnOnce("integrator.origin_inside",
                        "a scan's sensor origin lies behind an integrated surface (inside a wall?): its points are fused, "
                        "space carving is skipped for it; check the odometry or the extrinsics");
    }
  }

  // Phase 3: per hit block, before any voxel changes this scan: the points sorted into
  // runs per hit voxel (stable, so each run stays in scan order), each point's truncation,
  // which points cast a band (the strategy), and the blocks those bands reach.
  /// The hit block looked up (lookups only: no block is added before allocateBlocks, so
  /// safe in parallel) and the points sorted by (hit voxel, scan position): unique keys,
  /// so the order is fully determined. Their hit voxels are prefetched for planGroup.
  void sortGroup(SemanticMap& map, HitBlockGroup& g) {
    const SemanticMap::Block* hit = g.nb.blocks[kCentreSlot] = map.find(g.index);
    std::uint32_t* idx = partition_.order.data() + g.begin;
    const std::uint32_t n = g.end - g.begin;
    thread_local std::vector<std::uint64_t> keys;
    keys.resize(n);
    for (std::uint32_t k = 0; k < n; ++k) keys[k] = static_cast<std::uint64_t>(prepared_[idx[k]].local) << 32 | idx[k];
    std::sort(keys.begin(), keys.end());
    for (std::uint32_t k = 0; k < n; ++k) idx[k] = static_cast<std::uint32_t>(keys[k]);
    if (hit && semantics_)
      for (std::uint32_t k = 0; k < n; ++k) __builtin_prefetch(&hit->voxels[static_cast<std::size_t>(keys[k] >> 32)]);
  }

  void planGroup(HitBlockGroup& g) {
    const SemanticMap::Block* hit = g.nb.blocks[kCentreSlot];
    std::uint32_t* idx = partition_.order.data() + g.begin;
    const std::uint32_t n = g.end - g.begin;
    g.needed = 0;
    g.skipped_rays = 0;
    for (std::uint32_t k = 0; k != n; ++k) {
      PreparedPoint& P = prepared_[idx[k]];
      // Before mergeRun() moves a run's first point to the run's mean.
      if (keep_grouped_)
        grouped_.points[g.begin + k] = {(P.p - (P.voxel.cast<double>().array() + 0.5).matrix() * voxel_).cast<float>(), P.local};
      const SemanticVoxel* v = hit ? &hit->voxels[P.local] : nullptr;
      if (semantics_) {
        // eq. 3 with the voxel's current label at the hit, else the point's own.
        std::uint16_t l = v && v->label != kNoLabel ? v->label : P.label;
        const double f = l == kNoLabel ? 1.0 : lookups_.f_label[l];
        P.drop_off = l == kNoLabel || lookups_.drop_off[l];
        P.mu = dynamic_ ? static_cast<float>(dynamicTruncation(mu0_, f, rangeMultiplier(P.range, edges_, mults_), mu_min_, mu_max_))
                        : static_cast<float>(mu0_);
        if (v && v->instance != 0 && P.label != kNoLabel && v->label == P.label && v->weight > 0 && std::abs(v->sdf) <= instance_band_)
          seen_instance_[idx[k]] = v->instance;
        if (v && vetting_.enabled() && P.label != kNoLabel) opinion_[idx[k]] = mapOpinion(*v, P.label, confidence_(P.range), vetting_.params());
      } else {
        P.mu = static_cast<float>(mu0_);
        P.drop_off = true;
      }
    }
    for (std::uint32_t s = 0; s < n;) {
      std::uint32_t e = s;
      while (e < n && prepared_[idx[e]].local == prepared_[idx[s]].local) ++e;
      prepared_[idx[s]].carve = true;
      for (std::uint32_t k = s; k < e; ++k) {
        PreparedPoint& P = prepared_[idx[k]];
        P.cast = strategy_ == Strategy::Simple || k == s || (strategy_ == Strategy::Fast && static_cast<int>(k - s) < fast_rays_);
      }
      if (strategy_ == Strategy::Fast && static_cast<int>(e - s) > fast_rays_) g.skipped_rays += e - s - static_cast<std::uint32_t>(fast_rays_);
      if (strategy_ == Strategy::Merged) mergeRun(idx + s, e - s);
      s = e;
    }
    const double inv = 1.0 / voxel_;
    for (std::uint32_t k = 0; k != n; ++k) {
      const PreparedPoint& P = prepared_[idx[k]];
      if (!P.cast) continue;
      const Eigen::Vector3i va = ((P.p - P.mu * P.dir) * inv).array().floor().cast<int>();
      const Eigen::Vector3i vb = ((P.p + P.mu * P.dir) * inv).array().floor().cast<int>();
      g.needed |= bandBlockMask(va, vb, g.index);
    }
  }

  /// Voxblox's "merged": the points of one voxel cast one band from their mean (which
  /// stays inside the voxel), with the sum of their weights; the run's first point carries
  /// it. Ranges, labels and scores stay per point for the label vote.
  void mergeRun(const std::uint32_t* ids, std::size_t n) {
    if (n == 1) return;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    double w = 0;
    for (std::size_t k = 0; k < n; ++k) {
      mean += prepared_[ids[k]].p;
      w += prepared_[ids[k]].weight;
    }
    mean /= static_cast<double>(n);
    const Eigen::Vector3d ray = mean - origin_;
    const double r = ray.norm();
    PreparedPoint& first = prepared_[ids[0]];
    if (!(r > 0)) return;
    first.p = mean;
    first.dir = ray / r;
    first.weight = static_cast<float>(w);
  }

  // Phase 4: mask segments the map contradicts lose their votes (segment_vetting.hpp), then
  // this frame's segments (thing class + mask instance) are matched to map instances
  // (serial, over compact per-point arrays rather than the 100-byte prepared points).
  void vetAndAssignSegments() {
    if (vetting_.enabled()) {
      const std::vector<std::uint8_t>& vetoed = vetting_.vet(mask_segment_, opinion_);
      if (vetting_.vetoedSegments() > 0) {
        for (std::size_t i = 0; i < vetoed.size(); ++i)
          if (vetoed[i]) {
            prepared_[i].label = kNoLabel;  // its geometry is fused, its class is not voted
            segment_key_[i] = 0;
          }
        if (report_) {
          report_->count("integrator.segments_vetoed", vetting_.vetoedSegments());
          report_->count("integrator.points_vetoed", vetting_.vetoedPoints());
        }
      }
    }
    assignInstances();
  }

  void assignInstances() {
    const std::vector<std::uint16_t>& assigned = instances_.assign(segment_key_, seen_instance_, segment_of_);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, prepared_.size(), 4096), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i)
        if (segment_of_[i]) prepared_[i].instance = assigned[segment_of_[i] - 1];
    });
  }

  struct Pending {
    std::uint32_t group;
    int slot;
    BlockIndex key;
  };

  // Phase 5: resolves every needed neighbourhood block; refuses to grow beyond the budget
  // before allocating anything.
  std::vector<Pending> allocateBlocks(SemanticMap& map) {
    std::vector<Pending> pending;
    new_blocks_.clear();
    for (std::uint32_t gi = 0; gi < partition_.groups.size(); ++gi) {
      HitBlockGroup& g = partition_.groups[gi];
      for (int slot = 0; slot < kNeighbourhoodSlots; ++slot) {
        if (!(g.needed >> slot & 1u)) continue;
        const BlockIndex key = g.index + BlockIndex(slot % 3 - 1, slot / 3 % 3 - 1, slot / 9 - 1);
        SemanticMap::Block* b = slot == kCentreSlot ? g.nb.blocks[kCentreSlot] : map.find(key);
        g.nb.blocks[static_cast<std::size_t>(slot)] = b;
        if (!b) {
          pending.push_back({gi, slot, key});
          new_blocks_.try_emplace(key).first->second.key = key;
        }
      }
    }
    if (map.blockCount() + (map.fine() ? map.fine()->blockCount() : 0) + new_blocks_.size() > budget_blocks_)
      throw DataError("semantic_tsdf", "the map would grow beyond memory_budget_mb (" + std::to_string(map.blockCount()) + " blocks + " +
                                           std::to_string(new_blocks_.size()) + " new of " + std::to_string(sizeof(SemanticMap::Block)) +
                                           " bytes at voxel_size " + std::to_string(voxel_) +
                                           " m): raise the budget or the voxel size. The run stops here and exports what it has "
                                           "(with --save-map the map too, to continue with --load-map)");
    // Making a block zeroes its 16 KiB (and faults its pages in): done in parallel, the
    // blocks entered into the map one by one after.
    made_.clear();
    for (auto& [key, nb] : new_blocks_) made_.push_back(&nb);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, made_.size(), 16), [&](const auto& range) {
      for (std::size_t k = range.begin(); k != range.end(); ++k) {
        auto block = std::make_unique<SemanticMap::Block>();
        block->index = made_[k]->key;
        made_[k]->made = std::move(block);
      }
    });
    for (NewBlock* nb : made_) nb->block = &map.adopt(std::move(nb->made));
    for (const Pending& pd : pending)
      partition_.groups[pd.group].nb.blocks[static_cast<std::size_t>(pd.slot)] = new_blocks_[pd.key].block;
    return pending;
  }

  void prefetchPoints(const HitBlockGroup& g) const {
    const std::uint32_t* idx = partition_.order.data() + g.begin;
    for (std::uint32_t k = 0, n = g.end - g.begin; k < n; ++k) {
      const char* q = reinterpret_cast<const char*>(&prepared_[idx[k]]);
      __builtin_prefetch(q);
      __builtin_prefetch(q + sizeof(PreparedPoint) - 1);
    }
  }

  // Phase 6, one hit block: bands, then the label votes of its voxels.
  void castGroup(HitBlockGroup& g) {
    g.nb.touched = 0;
    g.nb.updates = 0;
    g.instances_count = 0;
    g.instances_overflow = false;
    const std::uint32_t* idx = partition_.order.data() + g.begin;
    const std::uint32_t n = g.end - g.begin;
    // Bands walked four ahead of their fusion, so that the misses on their voxels overlap.
    thread_local BandRing<4> ring;
    for (std::uint32_t k = 0; k < n; ++k) {
      const PreparedPoint& P = prepared_[idx[k]];
      if (P.cast) ring.push(g.nb, voxel_, P.p, P.dir, P.mu, P.weight, P.drop_off ? rules_ : rules_without_drop_off_);
    }
    ring.drain(g.nb);
    if (!semantics_) return;
    thread_local VoxelVote vote;
    for (std::uint32_t s = 0; s < n;) {
      std::uint32_t e = s;
      const std::uint16_t local = prepared_[idx[s]].local;
      // Most hit voxels hold one labelled point in a scan: its vote needs no tally.
      const PreparedPoint* single = nullptr;
      int labelled = 0;
      for (; e < n && prepared_[idx[e]].local == local; ++e)
        if (prepared_[idx[e]].label != kNoLabel) {
          single = &prepared_[idx[e]];
          ++labelled;
        }
      if (labelled == 1) {
        fuseVote(g, local, VoxelVote::Result{single->label, 1, single->range, single->score, single->instance});
      } else if (labelled > 1) {
        vote.clear();
        for (std::uint32_t k = s; k < e; ++k) {
          const PreparedPoint& P = prepared_[idx[k]];
          if (P.label != kNoLabel) vote.add(P.label, P.range, P.score, P.instance);
        }
        fuseVote(g, local, vote.winner());
      }
      s = e;
    }
  }

  /// eq. 2: one increment eta(r) (times the mean mask score with use_scores) to the
  /// voxel's winning label.
  void fuseVote(HitBlockGroup& g, std::uint16_t local, const VoxelVote::Result& win) {
    double inc = confidence_(win.mean_range);
    if (use_scores_) inc *= win.mean_score;
    if (!(inc > 0)) return;
    SemanticVoxel& v = g.nb.blocks[kCentreSlot]->voxels[local];
    const std::uint16_t before = v.label;
    addToHistogram(v, win.label, static_cast<float>(inc), lookups_.label_rule);
    // Instances are sticky: a voxel keeps its map instance while its class stays, so that
    // segments covering two instances keep providing co-occurrence evidence until the
    // consolidation merges them; a class change resets it.
    const std::uint16_t had = v.instance;
    if (v.label != before) v.instance = win.instance;
    else if (v.instance == 0 && v.label == win.label) v.instance = win.instance;
    if (v.instance != had && v.instance != 0) g.noteInstance(v.instance);
    g.nb.touched |= 1u << kCentreSlot;
  }

  // Phase 7. Three serial chores: the changed set (the framework's node-based set, a
  // cache miss an insert), the instance -> blocks index, and freeing blocks allocated for
  // a band's bounding box but never written. The first shares nothing with the other two,
  // so they run side by side.
  void finishScan(SemanticMap& map, BlockIndexSet& changed, const std::vector<Pending>& pending) {
    for (const Pending& pd : pending)
      if (partition_.groups[pd.group].nb.touched >> pd.slot & 1u) new_blocks_[pd.key].used = true;
    std::uint64_t updates = 0, skipped = 0;
    std::int64_t freed = 0;
    tbb::parallel_invoke(
        [&] {
          for (const HitBlockGroup& g : partition_.groups) {
            updates += g.nb.updates;
            skipped += g.skipped_rays;
            for (int slot = 0; slot < kNeighbourhoodSlots; ++slot)
              if (g.nb.touched >> slot & 1u) changed.insert(g.index + BlockIndex(slot % 3 - 1, slot / 3 % 3 - 1, slot / 9 - 1));
          }
        },
        [&] {
          for (const HitBlockGroup& g : partition_.groups) {
            if (g.instances_overflow) {
              instances_.blocks().noteBlock(*g.nb.blocks[kCentreSlot]);
            } else {
              for (int i = 0; i < g.instances_count; ++i) instances_.blocks().note(g.instances_set[static_cast<std::size_t>(i)], g.index);
            }
          }
          for (const auto& [key, nb] : new_blocks_)
            if (!nb.used) {
              map.erase(key);  // allocated for a band's bounding box, never written
              ++freed;
            }
        });
    if (!report_) return;
    report_->count("integrator.voxel_updates", static_cast<std::int64_t>(updates));
    report_->count("integrator.points_integrated", static_cast<std::int64_t>(partition_.order.size()));
    report_->count("integrator.blocks_allocated", static_cast<std::int64_t>(new_blocks_.size()) - freed);
    if (skipped) report_->count("integrator.rays_skipped_fast", static_cast<std::int64_t>(skipped));
  }

  struct NewBlock {
    BlockIndex key = BlockIndex::Zero();
    std::unique_ptr<SemanticMap::Block> made;  ///< until the map takes it
    SemanticMap::Block* block = nullptr;
    bool used = false;
  };

  const ClassTable& classes_;
  double voxel_, mu0_, mu_min_, mu_max_, min_range_, max_range_, instance_band_;
  ConfidenceTable confidence_;
  bool semantics_, dynamic_, use_scores_, carving_, origin_inside_ = false;
  int weighting_ = 0, fast_rays_ = 1;
  ConsolidationParams consolidation_;  ///< the final consolidation (label_islands.hpp)
  Strategy strategy_ = Strategy::Simple;
  FusionParams rules_, rules_without_drop_off_;
  std::vector<double> edges_, mults_;
  ClassLookups lookups_;
  std::size_t budget_blocks_ = 0;
  double budget_mb_ = 0;
  bool budget_auto_ = false;
  SourceLocation budget_where_;
  std::unique_ptr<tbb::task_arena> arena_;
  MapInstances instances_;
  FineLevel fine_;
  SegmentVetting vetting_;
  TsdfSettings settings_;  ///< the same settings, for strategy: reference

  // Per-scan scratch, kept to reuse its memory.
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  std::vector<PreparedPoint> prepared_;
  // Per point, beside prepared_ (same index), compact for the serial instance phase:
  // class << 32 | mask instance (0: no segment), the map instance seen at the hit voxel,
  // the point's segment + 1 (0: none).
  std::vector<std::uint64_t> segment_key_;
  std::vector<std::uint64_t> mask_segment_;  ///< as segment_key_, for every class (vetting)
  std::vector<MapOpinion> opinion_;          ///< what the hit voxel's settled label says of the point's
  std::vector<std::uint16_t> seen_instance_;
  std::vector<std::uint32_t> segment_of_;
  std::vector<VoxelIndex> hit_voxel_;  ///< for the partition (kNoVoxel: left out)
  ScanPartition partition_;
  bool keep_grouped_ = false;   ///< a later stage takes the scan's grouped points
  GroupedScanPoints grouped_;   ///< in partition_.order's order
  std::unordered_map<BlockIndex, NewBlock, BlockIndexHash> new_blocks_;
  std::vector<NewBlock*> made_;
};

}  // namespace

SEMESH_PLUGIN(SemanticTsdf, "semantic_tsdf", semesh::StageKind::Integrator,
              "label-aware TSDF fusion (dynamic truncation, histogram labels, map instances); semantics: false = geometry-only baseline",
              semesh::tsdf::parameterSchema)
