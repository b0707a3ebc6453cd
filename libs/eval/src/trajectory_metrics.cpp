#include "semesh/eval/trajectory_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include <Eigen/SVD>

#include "semesh/errors.hpp"

namespace semesh::eval {

Eigen::Isometry3d umeyama(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to, bool with_scale,
                          double* scale) {
  const std::size_t n = from.size();
  Eigen::Matrix<double, 3, Eigen::Dynamic> X(3, n), Y(3, n);
  for (std::size_t i = 0; i < n; ++i) {
    X.col(static_cast<Eigen::Index>(i)) = from[i];
    Y.col(static_cast<Eigen::Index>(i)) = to[i];
  }
  const Eigen::Matrix4d M = Eigen::umeyama(X, Y, with_scale);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Matrix3d sR = M.topLeftCorner<3, 3>();
  const double s = with_scale ? std::cbrt(sR.determinant()) : 1.0;
  T.linear() = sR / s;
  T.translation() = M.topRightCorner<3, 1>();
  if (scale) *scale = s;
  return T;
}

Eigen::Isometry3d alignPoses(const std::vector<Eigen::Isometry3d>& from, const std::vector<Eigen::Isometry3d>& to,
                             double orientation_weight_m2) {
  const std::size_t n = from.size();
  Eigen::Vector3d mean_from = Eigen::Vector3d::Zero(), mean_to = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    mean_from += from[i].translation();
    mean_to += to[i].translation();
  }
  mean_from /= static_cast<double>(n);
  mean_to /= static_cast<double>(n);
  // max tr(R^T M): M gathers the centred positions' cross-covariance and the orientation
  // pairs (|R Ra - Rb|_F^2 = 6 - 2 tr(R^T Rb Ra^T)).
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    M += (to[i].translation() - mean_to) * (from[i].translation() - mean_from).transpose();
    M += orientation_weight_m2 * to[i].linear() * from[i].linear().transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;  // a rotation, not a reflection
  Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
  A.linear() = svd.matrixU() * D * svd.matrixV().transpose();
  A.translation() = mean_to - A.linear() * mean_from;
  return A;
}

TrajectoryMetrics evaluateTrajectory(const std::vector<StampedPose>& est_in, const std::vector<StampedPose>& gt_in,
                                     const TrajectoryEvalOptions& o) {
  std::vector<StampedPose> gt = gt_in;
  std::sort(gt.begin(), gt.end(), [](const StampedPose& a, const StampedPose& b) { return a.stamp < b.stamp; });
  const Timestamp tol = fromSeconds(o.max_time_diff_s);
  std::vector<Eigen::Isometry3d> E, G;
  for (const auto& e : est_in) {
    auto hi = std::lower_bound(gt.begin(), gt.end(), e.stamp, [](const StampedPose& p, Timestamp t) { return p.stamp < t; });
    const StampedPose* best = nullptr;
    Timestamp bd = tol + 1;
    if (hi != gt.end() && hi->stamp - e.stamp < bd) {
      bd = hi->stamp - e.stamp;
      best = &*hi;
    }
    if (hi != gt.begin() && e.stamp - std::prev(hi)->stamp < bd) {
      bd = e.stamp - std::prev(hi)->stamp;
      best = &*std::prev(hi);
    }
    if (!best || bd > tol) continue;
    E.push_back(e.T_W_I);
    G.push_back(best->T_W_I);
  }
  if (E.size() < 3)
    throw Error("only " + std::to_string(E.size()) + " estimated poses have a ground-truth pose within " + std::to_string(o.max_time_diff_s) +
                " s; are both files on the same clock?");
  TrajectoryMetrics m;
  m.matched = E.size();
  std::vector<Eigen::Vector3d> pe, pg;
  for (std::size_t i = 0; i < E.size(); ++i) {
    pe.push_back(E[i].translation());
    pg.push_back(G[i].translation());
  }
  if (o.align == Alignment::Poses)
    m.alignment = alignPoses(E, G);
  else if (o.align != Alignment::None)
    m.alignment = umeyama(pe, pg, o.align == Alignment::Sim3, &m.scale);
  std::vector<double> err;
  for (std::size_t i = 0; i < E.size(); ++i) {
    const Eigen::Vector3d a = m.scale * (m.alignment.linear() * pe[i]) + m.alignment.translation();
    err.push_back((a - pg[i]).norm());
  }
  double sq = 0, sum = 0;
  for (double x : err) {
    sq += x * x;
    sum += x;
    m.ate_max = std::max(m.ate_max, x);
  }
  m.ate_rmse = std::sqrt(sq / err.size());
  m.ate_mean = sum / err.size();
  std::vector<double> sorted = err;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  m.ate_median = sorted[sorted.size() / 2];
  std::vector<double> dist(G.size(), 0.0);
  for (std::size_t i = 1; i < G.size(); ++i) dist[i] = dist[i - 1] + (G[i].translation() - G[i - 1].translation()).norm();
  m.path_length = dist.back();
  m.drift_percent = m.path_length > 0 ? 100.0 * err.back() / m.path_length : 0.0;
  // RPE over path-length segments: for each start i, the first j with dist[j] - dist[i] >= L.
  for (double L : o.segments_m) {
    RpeSegment seg;
    seg.length_m = L;
    double sq_t = 0, sum_pct = 0, sum_rot = 0;
    std::size_t j = 0;
    for (std::size_t i = 0; i < G.size(); ++i) {
      j = std::max(j, i);
      while (j < G.size() && dist[j] - dist[i] < L) ++j;
      if (j >= G.size()) break;
      const Eigen::Isometry3d dg = G[i].inverse() * G[j];
      Eigen::Isometry3d de = E[i].inverse() * E[j];
      de.translation() *= m.scale;
      const Eigen::Isometry3d err_rel = dg.inverse() * de;
      const double t = err_rel.translation().norm();
      const double r = Eigen::AngleAxisd(err_rel.linear()).angle() * 180.0 / M_PI;
      sq_t += t * t;
      sum_pct += 100.0 * t / (dist[j] - dist[i]);
      sum_rot += r / (dist[j] - dist[i]);
      ++seg.pairs;
    }
    if (seg.pairs) {
      seg.trans_rmse_m = std::sqrt(sq_t / seg.pairs);
      seg.trans_mean_percent = sum_pct / seg.pairs;
      seg.rot_mean_deg_per_m = sum_rot / seg.pairs;
    }
    m.rpe.push_back(seg);
  }
  return m;
}

nlohmann::json TrajectoryMetrics::toJson() const {
  nlohmann::json rp = nlohmann::json::array();
  for (const auto& s : rpe)
    rp.push_back({{"segment_m", s.length_m}, {"pairs", s.pairs}, {"trans_rmse_m", s.trans_rmse_m},
                  {"trans_mean_percent", s.trans_mean_percent}, {"rot_mean_deg_per_m", s.rot_mean_deg_per_m}});
  // The alignment as a row-major 4x4 (scale folded into the rotation part): maps the
  // estimate's world frame into the ground truth's, e.g. to compare meshes.
  nlohmann::json T = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T.push_back(r < 3 && c < 3 ? scale * alignment.linear()(r, c) : alignment.matrix()(r, c));
  return {{"T_gt_est", T}, {"matched_poses", matched}, {"ate_rmse_m", ate_rmse}, {"ate_mean_m", ate_mean}, {"ate_median_m", ate_median},
          {"ate_max_m", ate_max}, {"scale", scale}, {"path_length_m", path_length}, {"final_drift_percent", drift_percent}, {"rpe", rp}};
}

std::string TrajectoryMetrics::toText() const {
  std::ostringstream os;
  os << std::fixed << std::setprecision(4);
  os << "matched poses      " << matched << "\n";
  os << "path length        " << std::setprecision(2) << path_length << " m\n" << std::setprecision(4);
  os << "ATE RMSE           " << ate_rmse << " m (mean " << ate_mean << ", median " << ate_median << ", max " << ate_max << ")\n";
  if (scale != 1.0) os << "scale              " << scale << "\n";
  os << "final drift        " << std::setprecision(3) << drift_percent << " % of the path\n";
  for (const auto& s : rpe) {
    if (!s.pairs) {
      os << "RPE " << s.length_m << " m          (path too short)\n";
      continue;
    }
    os << "RPE " << std::setprecision(0) << s.length_m << " m  " << std::setprecision(4) << "trans RMSE " << s.trans_rmse_m << " m, "
       << std::setprecision(3) << s.trans_mean_percent << " %, rot " << s.rot_mean_deg_per_m << " deg/m (" << s.pairs << " pairs)\n";
  }
  return os.str();
}

}  // namespace semesh::eval
