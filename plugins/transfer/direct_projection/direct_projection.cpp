// LabelTransfer `direct_projection`: panoptic labels from camera frames onto the deskewed
// LiDAR points of the scans around them (the paper's eq. 1):
//   T_C_L = (T_W_I(t_C) T_I_L T_L_C)^-1 T_W_I(t_L) T_I_L
// with T_W_I(t) from the odometry at both stamps, so the platform's motion between the
// LiDAR and camera times is compensated. Points pass the ProjectionFilter chain; each
// survivor takes the class, instance and score of the mask segment at its pixel; all
// others go on unlabelled (geometry-only).
#include <memory>

#include <boost/filesystem.hpp>

#include "labelled_scan_writer.hpp"
#include "semesh/camera_model.hpp"
#include "semesh/plugin.hpp"
#include "semesh/util/numeric.hpp"

namespace {

using namespace semesh;
namespace fs = boost::filesystem;

struct Candidate {
  std::uint16_t label;
  std::uint32_t instance;
  float score;
};

class DirectProjection : public LabelTransfer {
 public:
  explicit DirectProjection(const StageInit& init)
      : calib_(init.calibration), motion_correction_(init.params.getBool("motion_correction")),
        min_score_(static_cast<float>(init.params.getDouble("min_score"))), min_depth_(init.params.getDouble("min_depth")) {
    for (const auto& c : calib_.cameras) models_.emplace_back(c.intrinsics);
    if (calib_.cameras.empty()) throw init.params.error("motion_correction", "label transfer needs cameras: set calibration.camchain");
    if (init.params.getBool("write_labelled")) {
      if (init.out_dir.empty()) return;  // `semesh validate`: nothing is written
      labelled_dir_ = (fs::path(init.out_dir) / "labelled").string();
      fs::create_directories(labelled_dir_);
      writer_ = std::make_unique<transfer::LabelledScanWriter>();
    }
  }

  bool needsCameras() const override { return true; }
  bool readsImagePixels() const override { return false; }  // masks, stamps and cameras only

  void transfer(const TransferInput& in, LabelledCloud& out) override {
    const LidarCloud& scan = *in.scan.deskewed;
    toUnlabelled(scan, out);
    found_.clear();
    std::size_t frame_slot = 0;
    for (const LabelledFrame& f : in.frames) {
      ++frame_slot;
      if (!f.mask) continue;  // counted by the pipeline: geometry-only
      if (f.frame.camera_index < 0 || f.frame.camera_index >= static_cast<int>(models_.size())) {
        if (report_) report_->warnOnce("transfer.uncalibrated", "label transfer: frames of an uncalibrated camera were ignored");
        continue;
      }
      projectFrame(in, f, frame_slot, out);
    }
    resolve(out);
    if (!labelled_dir_.empty()) {
      // Named by the scan's own stamp (its first point), as the recording and ground truth name it.
      std::int32_t last = 0;
      for (const auto& p : scan.points) last = std::max(last, p.t_ns);
      writer_->write((fs::path(labelled_dir_) / (std::to_string(in.scan.stamp - last) + ".pcd")).string(), out);
    }
  }

  /// Every labelled scan is on disk when the stage has finished.
  void finish() override {
    if (writer_) writer_->finish();
  }

 private:
  void projectFrame(const TransferInput& in, const LabelledFrame& f, std::size_t slot, LabelledCloud& out) {
    const auto cam = static_cast<std::size_t>(f.frame.camera_index);
    const CameraModel& model = models_[cam];
    const PanopticMask& mask = *f.mask;
    if (mask.segment_ids.cols != model.width() || mask.segment_ids.rows != model.height())
      throw DataError(calib_.cameras[cam].name, "mask is " + std::to_string(mask.segment_ids.cols) + "x" + std::to_string(mask.segment_ids.rows) +
                                                    " but the camera is " + std::to_string(model.width()) + "x" + std::to_string(model.height()));
    Eigen::Isometry3d T_C_L = calib_.T_C_L(cam);
    if (motion_correction_) {
      const auto T_W_I_c = in.odometry.poseAt(f.frame.stamp);
      if (!T_W_I_c) {
        if (report_) report_->count("transfer.frames_outside_odometry_window");
        return;
      }
      T_C_L = calib_.cameras[cam].T_C_I * T_W_I_c->inverse() * in.scan.T_W_I * calib_.T_I_L;
    }
    ProjectedPoints pts;
    const LidarCloud& scan = *in.scan.deskewed;
    pts.pixels.reserve(scan.size() / 4);
    std::size_t in_front = 0;
    const Eigen::Matrix3d R = T_C_L.linear();
    const Eigen::Vector3d t = T_C_L.translation();
    for (std::size_t i = 0; i < scan.size(); ++i) {
      const Eigen::Vector3d p = R * scan[i].getVector3fMap().cast<double>() + t;
      if (p.z() > min_depth_) ++in_front;
      Eigen::Vector2d uv;
      if (!model.project(p, uv, min_depth_)) continue;
      pts.pixels.emplace_back(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
      pts.depths.push_back(static_cast<float>(p.z()));
      pts.indices.push_back(static_cast<std::uint32_t>(i));
    }
    if (in_front == 0 && report_)
      report_->warnOnce("transfer.behind." + calib_.cameras[cam].name,
                        "label transfer: no LiDAR point lies in front of " + calib_.cameras[cam].name + " (is its extrinsic right?)");
    pts.keep.assign(pts.indices.size(), 1);
    for (std::uint32_t idx : pts.indices) ++out[idx].views;
    for (ProjectionFilter* filter : in.filters) filter->filter(mask, pts);
    std::size_t kept = 0;
    for (std::size_t k = 0; k < pts.indices.size(); ++k) {
      if (!pts.keep[k]) continue;
      const int u = static_cast<int>(roundHalfAway(pts.pixels[k].x)), v = static_cast<int>(roundHalfAway(pts.pixels[k].y));
      const std::int32_t id = mask.segment_ids.at<std::int32_t>(v, u);
      if (id == 0) continue;
      const PanopticSegment* seg = mask.find(static_cast<std::uint32_t>(id));
      if (!seg || seg->score < min_score_ || seg->category_id >= kNoLabel) continue;
      // Instance ids are frame-local segments; made unique within the scan by the frame.
      found_.push_back({pts.indices[k],
                        {static_cast<std::uint16_t>(seg->category_id),
                         static_cast<std::uint32_t>(slot << 16) | (static_cast<std::uint32_t>(id) & 0xFFFF), seg->score}});
      ++kept;
    }
    if (report_) {
      report_->count("transfer.points_projected", static_cast<std::int64_t>(pts.indices.size()));
      report_->count("transfer.points_labelled_by_frames", static_cast<std::int64_t>(kept));
      report_->count("transfer.frames_used");
    }
  }

  /// A point seen by several frames takes the class with the largest summed score (the
  /// best-agreeing label), and the instance and score of that class's best candidate.
  void resolve(LabelledCloud& out) {
    // The candidates, found frame by frame, grouped by point with a counting sort that
    // keeps each point's in frame order (ties go to the earlier frame). One flat buffer
    // reused scan after scan: a vector per point cost millions of allocations per run.
    const std::size_t n = out.size();
    first_.assign(n + 1, 0);
    for (const auto& f : found_) ++first_[f.point + 1];
    for (std::size_t i = 0; i < n; ++i) first_[i + 1] += first_[i];
    grouped_.resize(found_.size());
    next_.assign(first_.begin(), first_.end() - 1);
    for (const auto& f : found_) grouped_[next_[f.point]++] = f.candidate;
    std::int64_t labelled = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Candidate* begin = grouped_.data() + first_[i];
      const Candidate* end = grouped_.data() + first_[i + 1];
      if (begin == end) continue;
      const Candidate* best = begin;
      if (end - begin > 1) {
        float best_sum = -1;
        for (const Candidate* a = begin; a != end; ++a) {
          float sum = 0;
          for (const Candidate* b = begin; b != end; ++b) sum += b->label == a->label ? b->score : 0.0f;
          if (sum > best_sum || (sum == best_sum && a->score > best->score)) {
            best_sum = sum;
            best = a;
          }
        }
        for (const Candidate* a = begin; a != end; ++a)
          if (a->label == best->label && a->score > best->score) best = a;
      }
      out[i].label = best->label;
      out[i].instance = best->instance;
      out[i].confidence = best->score;
      ++labelled;
    }
    if (report_) report_->count("transfer.points_labelled", labelled);
  }

  const Calibration& calib_;
  std::vector<CameraModel> models_;
  bool motion_correction_;
  float min_score_;
  double min_depth_;
  std::string labelled_dir_;
  std::unique_ptr<transfer::LabelledScanWriter> writer_;
  struct Found {
    std::uint32_t point;
    Candidate candidate;
  };
  std::vector<Found> found_;             ///< this scan's candidates, in frame order
  std::vector<std::uint32_t> first_, next_;  ///< per point: where its candidates start / go next
  std::vector<Candidate> grouped_;       ///< the candidates grouped by point
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::boolean("motion_correction", true, "use the odometry's poses at the LiDAR and camera stamps (eq. 1); false: static extrinsic only"),
          ParamSpec::real("min_score", 0.0, "segments scoring lower give no label").range(0, 1),
          ParamSpec::real("min_depth", 0.1, "points closer to the camera than this are not projected [m]").range(0.001, 100),
          ParamSpec::boolean("write_labelled", false, "write OUT/labelled/<scan_stamp_ns>.pcd for every scan")};
}

}  // namespace

SEMESH_PLUGIN(DirectProjection, "direct_projection", semesh::StageKind::LabelTransfer,
              "panoptic labels onto deskewed LiDAR points by ego-motion-compensated projection (eq. 1)", schema)
