#include "parameters.hpp"

namespace semesh::tsdf {

std::vector<ParamSpec> parameterSchema() {
  return {ParamSpec::boolean("semantics", true, "label-aware fusion; false: the geometry-only baseline"),
          ParamSpec::boolean("dynamic_truncation", true, "eq. 3 (with semantics): class and range multipliers; false: always mu0"),
          ParamSpec::boolean("class_drop_off", true, "with semantics: classes whose table entry says drop_off: false (floor, ceiling) fuse without eq. 4a"),
          ParamSpec::real("truncation_voxels", 3.0, "mu0, the base truncation, in voxels").range(0.5, 7),
          ParamSpec::real("truncation_min_voxels", 1.0, "mu_min in voxels").range(0.1, 7),
          ParamSpec::real("truncation_max_voxels", 6.0, "mu_max in voxels (below a block edge of 8)").range(0.1, 7),
          ParamSpec::realList("range_buckets", {10.0, 30.0}, "f_range bucket edges [m]").range(0, 10000),
          ParamSpec::realList("range_multipliers", {1.0, 1.0, 1.0},
                              "f_range per bucket (one more than edges); 1: a LiDAR whose noise does not grow with range (the paper: 1, 1.2, 1.5)")
              .range(0.01, 100),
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
          ParamSpec::text("strategy", "simple",
                          "simple: every point casts its band; merged: one band per voxel of points, from their mean (Voxblox); "
                          "fast: at most fast_rays_per_voxel bands per hit voxel, the rest skipped; reference: simple's "
                          "equations written plainly, serial, without instances or carving (reference_integration.hpp)")
              .oneOf({"simple", "merged", "fast", "reference"}),
          ParamSpec::integer("fast_rays_per_voxel", 1, "fast: bands cast per hit voxel and scan").range(1, 1000),
          ParamSpec::boolean("space_carving", false, "fuse the free space from the sensor up to each band into existing blocks"),
          ParamSpec::real("thin_label_share", 0.0,
                          "a thin class (class table thin: true) labels a voxel holding this share of its label votes; 0: the majority always")
              .range(0.0, 1.0),
          ParamSpec::boolean("facing_check", true,
                             "a label of a class whose surfaces face up (class table faces: up, e.g. floor) on a point above the "
                             "sensor, or down (ceiling) below it, is dropped; the point's geometry is fused"),
          ParamSpec::realList("world_up", {0.0, 0.0, 1.0}, "the map frame's up direction, for facing_check (lio's world: +z)")
              .range(-1e6, 1e6),
          ParamSpec::boolean("segment_vetting", true,
                             "a mask segment whose points mostly hit voxels the map has settled as another class gives no label votes"),
          ParamSpec::real("vetting_evidence", 3.0, "a voxel's label is settled at this many full-score votes at the point's range").range(0.0, 1e6),
          ParamSpec::real("vetting_disagreement", 0.6, "share of a segment's checked points on settled voxels of another class that vetoes it")
              .range(0.0, 1.0),
          ParamSpec::integer("vetting_min_points", 20, "segments with fewer points on settled voxels are not judged").range(1, 1000000),
          ParamSpec::integer("label_island_voxels", 10,
                             "before the final mesh, a class holding fewer connected surface voxels than this loses their votes (0: off)")
              .range(0, 1000000),
          ParamSpec::real("min_object_area", 0.1,
                          "before the final mesh, an object (thing instance) with less surface than this loses its class (0: off) [m^2]")
              .range(0, 1e6),
          ParamSpec::real("min_stuff_area", 0.2,
                          "... and a stuff class (wall, floor, stairs) with less surface in the whole map [m^2]").range(0, 1e6),
          ParamSpec::boolean("remainder_folding", true,
                             "with fragment_folding, before the final mesh: thing surface without an instance joins the object it touches, "
                             "or loses its class when it touches none and is under fragment_voxels"),
          ParamSpec::boolean("instances", true, "greedy assignment of mask segments of thing classes to map instances"),
          ParamSpec::boolean("stuff_instances", false, "also give stuff classes (wall, floor: the class table's thing: false) map instances"),
          ParamSpec::boolean("consolidation", true, "merge map instances that segments keep covering together"),
          ParamSpec::real("instance_min_overlap", 0.2, "share of a segment's points that must hit a map instance to match it").range(0.0, 1.0),
          ParamSpec::integer("instance_min_points", 10, "unmatched segments with fewer points get no new instance").range(1, 1000000),
          ParamSpec::integer("instance_merge_after", 3, "frames of co-occurrence before two instances merge").range(1, 100000),
          ParamSpec::real("instance_merge_containment", 0.5,
                          "co-occurrence needs the segment to hold this share of the other instance's hits in the frame")
              .range(0.0, 1.0),
          ParamSpec::boolean("fragment_folding", true, "fold small instances into the larger instance of their class they touch"),
          ParamSpec::integer("fragment_voxels", 40, "instances with fewer surface voxels are folded into a touching larger one").range(0, 1000000),
          ParamSpec::real("fragment_share", 0.2, "... and so are instances smaller than this share of the one they touch most").range(0.0, 1.0),
          ParamSpec::integer("instance_min_voxels", 8, "an instance this small touching none of its class joins the class's remainder (instance 0)")
              .range(0, 1000000),
          ParamSpec::integer("touch_voxels", 8, "folding: two instances of a class whose surfaces touch over this many voxel pairs, "
                             "and that no frame showed as two segments, become one").range(1, 1000000),
          ParamSpec::integer("orphan_rounds", 3, "folding: thing surface without an instance joins a touching instance of its class, "
                             "growing this many voxels").range(0, 100),
          ParamSpec::integer("fragment_folding_every", 20, "scans between foldings while the map is built (and once after the last)").range(1, 1000000),
          ParamSpec::real("instance_band_voxels", 1.0, "a hit overlaps a voxel's instance when |phi| is within this many voxels").range(0, 7),
          ParamSpec::integer("threads", 0, "worker threads (0: all cores); results do not depend on it").range(0, 1024),
          ParamSpec::boolean("fine_level", false,
                             "class-adaptive resolution: blocks where the map labels a class with `resolution: fine` (class table) "
                             "are refined to half the voxel edge (needs semantics)"),
          ParamSpec::real("fine_min_weight", 2.0, "a coarse voxel's fused weight before its class may refine its blocks").range(0, 1e9),
          ParamSpec::real("fine_surface_voxels", 1.0, "a coarse voxel refines when |sdf| is within this many voxels").range(0, 10),
          ParamSpec::real("fine_prior_weight", 1.0,
                          "a refined block starts from the coarse level, with at most this weight per voxel").range(1e-3, 1e9),
          ParamSpec::real("fine_behind_voxels", 2.0,
                          "on the finer level, a band whose hit has a fine class reaches this many fine voxels behind the hit "
                          "(at most its truncation): nothing solid lies further behind a post")
              .range(0, 100),
          ParamSpec::real("memory_budget_mb", 0,
                          "the map may not grow beyond this; the run stops with an error and exports what exists. 0: what the "
                          "machine can give at start, less the rest of the run; a budget it cannot give is refused at start [MiB]")
              .range(0, 1e7)};
}

FineLevelParams fineLevelParams(const ParamSet& p, const ClassTable& classes, bool semantics, std::size_t budget_blocks) {
  FineLevelParams f;
  f.max_blocks = budget_blocks / 4 * 3;  // a quarter kept for the coarse level's growth
  f.enabled = semantics && p.getBool("fine_level");
  f.fine_by_label.assign(0x10000, 0);
  for (const ClassInfo& c : classes.all()) f.fine_by_label[c.id] = c.fine_resolution;
  f.min_weight = static_cast<float>(p.getDouble("fine_min_weight"));
  f.surface_voxels = static_cast<float>(p.getDouble("fine_surface_voxels"));
  f.prior_weight = static_cast<float>(p.getDouble("fine_prior_weight"));
  f.behind_voxels = static_cast<float>(p.getDouble("fine_behind_voxels"));
  return f;
}

InstanceParams instanceParams(const ParamSet& p, bool semantics) {
  InstanceParams ip;
  ip.assign = semantics && p.getBool("instances");
  ip.consolidate = p.getBool("consolidation");
  ip.min_overlap = p.getDouble("instance_min_overlap");
  ip.min_segment_points = static_cast<int>(p.getInt("instance_min_points"));
  ip.merge_after = static_cast<int>(p.getInt("instance_merge_after"));
  ip.merge_containment = p.getDouble("instance_merge_containment");
  return ip;
}

FragmentParams fragmentParams(const ParamSet& p, bool instances) {
  FragmentParams fp;
  fp.enabled = instances && p.getBool("fragment_folding");
  fp.fragment_voxels = static_cast<int>(p.getInt("fragment_voxels"));
  fp.fragment_share = p.getDouble("fragment_share");
  fp.min_voxels = static_cast<int>(p.getInt("instance_min_voxels"));
  fp.every_scans = static_cast<int>(p.getInt("fragment_folding_every"));
  fp.orphan_rounds = static_cast<int>(p.getInt("orphan_rounds"));
  fp.touch_voxels = static_cast<int>(p.getInt("touch_voxels"));
  return fp;
}

ClassLookups classLookups(const ClassTable& classes, const ParamSet& p) {
  const bool class_drop_off = p.getBool("class_drop_off"), stuff_instances = p.getBool("stuff_instances");
  ClassLookups l;
  l.f_label.assign(0x10000, 1.0f);
  l.known.assign(0x10000, 0);
  l.drop_off.assign(0x10000, 1);
  l.instanced.assign(0x10000, 1);
  for (const ClassInfo& c : classes.all()) {
    l.drop_off[c.id] = !class_drop_off || c.drop_off;
    l.f_label[c.id] = static_cast<float>(c.truncation_multiplier);
    l.known[c.id] = 1;
    l.instanced[c.id] = c.is_thing || stuff_instances;
  }
  l.label_rule.thin_share = static_cast<float>(p.getDouble("thin_label_share"));
  if (l.label_rule.thin_share > 0) {
    l.label_rule.thin.assign(0x10000, 0);
    for (const ClassInfo& c : classes.all()) l.label_rule.thin[c.id] = c.thin;
  }
  if (p.getBool("semantics") && p.getBool("facing_check")) {
    const std::vector<double> up = p.getDoubleList("world_up");
    if (up.size() != 3) throw p.error("world_up", "expected [x, y, z]");
    const Eigen::Vector3d u(up[0], up[1], up[2]);
    if (!(u.norm() > 1e-9)) throw p.error("world_up", "must not be the zero vector");
    l.facing = FacingCheck(classes, u);
  }
  return l;
}

ConsolidationParams consolidationParams(const ParamSet& p, const FragmentParams& fragments) {
  ConsolidationParams cp;
  cp.island_voxels = static_cast<int>(p.getInt("label_island_voxels"));
  cp.min_object_area = p.getDouble("min_object_area");
  cp.min_stuff_area = p.getDouble("min_stuff_area");
  cp.remainder_min_voxels = fragments.enabled && p.getBool("remainder_folding") ? fragments.fragment_voxels : -1;
  return cp;
}

VettingParams vettingParams(const ParamSet& p, bool semantics) {
  VettingParams vp;
  vp.enabled = semantics && p.getBool("segment_vetting");
  vp.evidence = p.getDouble("vetting_evidence");
  vp.disagreement = p.getDouble("vetting_disagreement");
  vp.min_points = static_cast<int>(p.getInt("vetting_min_points"));
  return vp;
}

}  // namespace semesh::tsdf
