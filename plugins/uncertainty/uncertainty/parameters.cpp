#include "parameters.hpp"

namespace semesh::unc {

std::vector<ParamSpec> parameterSchema() {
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
          ParamSpec::integer("update_every", 40,
                             "score every N scans the voxels hit since the last time (one EMA step per scan that hit the voxel)")
              .range(1, 100000),
          ParamSpec::integer("max_waiting_points", 1 << 21,
                             "points kept between scorings to be folded together (16 bytes each, grouped; 12 more while waiting to be grouped here); "
                             "more are folded early, with the same result")
              .range(1, 1 << 26),
          ParamSpec::boolean("grouped_points", true,
                             "take the scan's points as the integrator grouped them (by block and voxel), when it offers "
                             "them, instead of grouping them again; the same statistics either way"),
          ParamSpec::boolean("score_read_voxels_only", true,
                             "score only the hit voxels whose scores an output reads (surface voxels, and the nearer end of "
                             "each voxel edge the surface crosses: mesh vertices take theirs); the others wait, with their EMA "
                             "steps, until they are, or the end of the run. false: score every hit voxel"),
          ParamSpec::real("max_points_per_voxel", 1000, "point statistics are halved beyond this count (forgetting)").range(10, 1e9),
          ParamSpec::integer("threads", 0, "worker threads (0: all cores)").range(0, 1024)};
}

}  // namespace semesh::unc
