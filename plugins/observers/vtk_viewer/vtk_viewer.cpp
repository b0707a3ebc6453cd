// Observer `vtk_viewer`: a VTK window that shows the mesh growing block by block, the
// trajectory, the current scan coloured by its transferred labels and the current camera
// frame with its mask; `semesh run PIPELINE.yaml --view` adds it.
#include <chrono>

#include "semesh/viewer/display.hpp"
#include "live_viewer.hpp"
#include "semesh/log.hpp"
#include "semesh/util/mesh_export.hpp"
#include "semesh/plugin.hpp"

namespace {

using namespace semesh;
using namespace semesh::live;

class VtkViewer : public Observer {
 public:
  explicit VtkViewer(const StageInit& init) : classes_(init.classes), out_dir_(init.out_dir) {
    const ParamSet& p = init.params;
    settings_.width = static_cast<int>(p.getInt("width"));
    settings_.height = static_cast<int>(p.getInt("height"));
    settings_.max_fps = p.getDouble("max_fps");
    settings_.render_share = p.getDouble("render_share");
    settings_.colour = p.getString("colour");
    settings_.point_size = p.getDouble("point_size");
    settings_.show_scan = p.getBool("show_scan");
    settings_.show_trajectory = p.getBool("show_trajectory");
    settings_.show_camera = p.getBool("show_camera");
    settings_.tau_sem = p.getDouble("tau_sem");
    settings_.tau_geom = p.getDouble("tau_geom");
    settings_.classes = &classes_;
    settings_.screenshot_dir = out_dir_.empty() ? "." : out_dir_;
    hold_ = p.getBool("hold");
    screenshot_file_ = p.getString("screenshot_at_end");
  }

  void start(RunReport& report) override {
    Observer::start(report);
    if (!screenshot_file_.empty()) screenshot_path_ = prepareOutputFile(out_dir_, screenshot_file_);
    view::enableXThreads();  // the render thread talks to X
    const auto t0 = std::chrono::steady_clock::now();
    viewer_ = std::make_unique<LiveViewer>(settings_);
    report.set("viewer.start_seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    logInfo("vtk_viewer: window open (keys: 1-6 colouring, space pause, n step, k screenshot)");
  }

  void onScan(const ScanUpdate& u) override {
    if (!viewer_ || viewer_->closed()) return;
    const auto t0 = std::chrono::steady_clock::now();
    mesher_ = u.mesher;
    LiveUpdate update;
    update.scan_number = u.scan_number;
    if (u.mesher) {
      // Block meshes are copied only when the renderer has taken the last batch: while it
      // is behind, the changed blocks are remembered and copied once, as they are then.
      for (const BlockIndex& b : u.mesher->lastRemeshed()) stale_blocks_.insert(b);
      if (!stale_blocks_.empty() && viewer_->readyForBlocks()) collectBlocks(*u.mesher, update);
    }
    update.new_positions.push_back(u.T_W_I.translation().cast<float>());
    if (u.points_L) update.scan = worldScan(*u.points_L, u.T_W_I);
    if (u.frames && !u.frames->empty()) update.frame = u.frames->back();
    viewer_->post(std::move(update));
    hand_off_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    viewer_->waitWhilePaused(u.stop_requested);
  }

  void finish() override {
    if (!viewer_) return;
    const auto t0 = std::chrono::steady_clock::now();
    if (mesher_ && !viewer_->closed()) {
      for (const BlockIndex& b : mesher_->lastRemeshed()) stale_blocks_.insert(b);  // what the mesher's finish() meshed
      LiveUpdate last;
      collectBlocks(*mesher_, last);
      viewer_->post(std::move(last));
    }
    if (!screenshot_path_.empty() && !viewer_->closed()) {
      viewer_->screenshot(screenshot_path_);
      if (report_) report_->set("viewer.screenshot", screenshot_path_);
    }
    if (report_) {
      report_->set("viewer.finish_seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      report_->set("viewer.frames_rendered", viewer_->framesRendered());
      report_->set("viewer.hand_off_seconds", hand_off_s_);
    }
  }

  void runEnded(const std::atomic<bool>* stop) override {
    if (!viewer_) return;
    if (hold_ && !viewer_->closed()) {
      logInfo("vtk_viewer: the run is over and its files are written; close the window (or press q) to exit");
      viewer_->waitUntilClosed(stop);
    }
    viewer_.reset();
  }

 private:
  void collectBlocks(const Mesher& mesher, LiveUpdate& update) {
    for (const BlockIndex& b : stale_blocks_) {
      auto mesh = std::make_shared<SemanticMesh>();
      if (mesher.blockMesh(b, *mesh)) update.blocks[b] = std::move(mesh);
      else update.blocks[b] = nullptr;
    }
    stale_blocks_.clear();
  }

  static std::shared_ptr<const view::ViewData> worldScan(const LabelledCloud& pts, const Eigen::Isometry3d& T_W_I) {
    // Points are in the LiDAR frame; the pose is the IMU's. The offset between the two
    // (centimetres) does not matter for a preview, and the viewer has no calibration.
    auto d = std::make_shared<view::ViewData>();
    d->source = "scan";
    const Eigen::Isometry3f T = T_W_I.cast<float>();
    d->points.reserve(pts.size());
    auto& label = d->properties["label"];
    label.reserve(pts.size());
    for (const LabelledPoint& p : pts.points) {
      const Eigen::Vector3f q(p.x, p.y, p.z);
      if (!q.allFinite()) continue;
      d->points.push_back(T * q);
      label.push_back(p.label);
    }
    return d;
  }

  const ClassTable& classes_;
  std::string out_dir_, screenshot_file_, screenshot_path_;
  ViewerSettings settings_;
  bool hold_ = true;
  const Mesher* mesher_ = nullptr;
  BlockIndexSet stale_blocks_;  ///< re-meshed since the last copy to the renderer
  std::unique_ptr<LiveViewer> viewer_;
  double hand_off_s_ = 0;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::integer("width", 1280, "window width [px]").range(64, 16384),
          ParamSpec::integer("height", 800, "window height [px]").range(64, 16384),
          ParamSpec::real("max_fps", 5.0, "render at most this often; frames are drawn only when something changed").range(0.2, 120),
          ParamSpec::real("render_share", 0.1,
                          "frames are spaced so that drawing takes at most this share of the time (software OpenGL is slow)")
              .range(0.01, 1),
          ParamSpec::text("colour", "label", "mesh colouring at start (keys 1-6 switch it)")
              .oneOf({"label", "instance", "s_sem", "s_geom", "category", "height"}),
          ParamSpec::real("point_size", 2.0, "size of the current scan's points [px]").range(1, 20),
          ParamSpec::boolean("show_scan", true, "draw the current scan, coloured by its transferred labels"),
          ParamSpec::boolean("show_trajectory", true, "draw the trajectory"),
          ParamSpec::boolean("show_camera", true, "the current camera frame with its mask as an inset"),
          ParamSpec::real("tau_sem", 0.5, "category colouring: semantic flag threshold").range(0, 1),
          ParamSpec::real("tau_geom", 0.5, "category colouring: geometric flag threshold").range(0, 1),
          ParamSpec::boolean("hold", true, "after the run (files written) keep the window open until it is closed"),
          ParamSpec::text("screenshot_at_end", "", "write a PNG of the final view (relative to the output folder); \"\" = none")};
}

}  // namespace

SEMESH_PLUGIN(VtkViewer, "vtk_viewer", semesh::StageKind::Observer,
              "live VTK window: the mesh as it grows, trajectory, current scan and camera frame; pause, step, screenshots",
              schema)
