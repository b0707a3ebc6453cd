#pragma once
// The stage interfaces. A plugin implements exactly one of them. The pipeline calls them in
// this order for every LiDAR scan:
//   DataSource -> Odometry -> LabelTransfer (+ ProjectionFilter chain, with MaskSource masks)
//   -> Integrator -> Uncertainty -> Mesher -> Observers;  Exporters at the end.
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "semesh/calibration.hpp"
#include "semesh/class_table.hpp"
#include "semesh/export.hpp"
#include "semesh/mesh.hpp"
#include "semesh/messages.hpp"
#include "semesh/params.hpp"
#include "semesh/report.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh {

enum class StageKind {
  DataSource,
  Odometry,
  MaskSource,
  ProjectionFilter,
  LabelTransfer,
  Integrator,
  Mesher,
  Uncertainty,
  Exporter,
  Observer
};

/// The pipeline-file key of a stage kind ("source", "odometry", ..., "filters", ...).
SEMESH_API const char* stageKey(StageKind kind);
/// Human name ("data source", "odometry", ...).
SEMESH_API const char* stageName(StageKind kind);
SEMESH_API const std::vector<StageKind>& allStageKinds();

/// What a plugin's factory receives. `calibration` and `classes` outlive the stage, so a
/// stage may keep references to them; `params` is valid only while the factory runs.
struct StageInit {
  const ParamSet& params;
  const Calibration& calibration;
  const ClassTable& classes;
  std::string out_dir;  ///< the run's output folder (may be empty for `validate`)
  /// The map's voxel edge [m] (the pipeline's `map.voxel_size`): the map owns it, every
  /// stage is told it, none keeps a setting of its own.
  double voxel_size = 0.1;
};

/// Base of every stage.
class SEMESH_API Stage {
 public:
  virtual ~Stage();
  /// Called once before the first event; `report` lives until after finish().
  virtual void start(RunReport& report) { report_ = &report; }
  /// Called once after the last event (also after an interrupt).
  virtual void finish() {}

 protected:
  RunReport* report_ = nullptr;
};

class SEMESH_API DataSource : public Stage {
 public:
  ~DataSource() override;
  /// Next message in time order; false at the end of the recording.
  virtual bool next(SensorEvent& event) = 0;
  /// Number of LiDAR scans, when known in advance (for progress / ETA).
  virtual std::optional<std::size_t> expectedScans() const { return std::nullopt; }
  /// What the recording will deliver, as far as the source knows before reading it (unset:
  /// not known), so that a pipeline that cannot work is refused before the run.
  struct Streams {
    std::optional<bool> imu;
    std::optional<std::size_t> cameras;
  };
  virtual Streams streams() const { return {}; }
  /// The host says, before start(), whether any stage of the pipeline reads the pixels of
  /// camera frames (MaskSource / LabelTransfer / Observer::readsImagePixels()). When none
  /// does, a source should deliver frames with their stamp and camera but an empty image,
  /// and skip decoding: a JPEG per frame is a tenth of a run's CPU time when the masks come
  /// from disk.
  void setImagePixelsNeeded(bool needed) { image_pixels_needed_ = needed; }

 protected:
  bool imagePixelsNeeded() const { return image_pixels_needed_; }

 private:
  bool image_pixels_needed_ = true;
};

/// A scan after odometry: deskewed to its end time, with the IMU pose at that time.
struct OdometryOutput {
  Timestamp stamp = 0;  ///< scan end time (every deskewed point is expressed at this time)
  Eigen::Isometry3d T_W_I = Eigen::Isometry3d::Identity();
  LidarCloud::Ptr deskewed;  ///< points in frame L at `stamp`; t_ns kept from the input
  int lidar_index = 0;
};

class SEMESH_API Odometry : public Stage {
 public:
  ~Odometry() override;
  virtual void addImu(const ImuSample& imu) = 0;
  /// Registers a scan; false when the scan produced no pose (e.g. still initialising).
  virtual bool processScan(const LidarScan& scan, OdometryOutput& out) = 0;
  /// T_W_I at time t for any t inside the processed window (camera stamps between scans).
  virtual std::optional<Eigen::Isometry3d> poseAt(Timestamp t) const = 0;
  /// True when no pose comes without IMU data (an inertial odometry).
  virtual bool needsImu() const { return false; }
};

class SEMESH_API MaskSource : public Stage {
 public:
  ~MaskSource() override;
  /// The panoptic mask of a frame, or nullptr when the frame has none (geometry-only).
  virtual std::shared_ptr<const PanopticMask> maskFor(const CameraFrame& frame) = 0;
  /// False when maskFor() reads only the frame's stamp and camera (masks from files), so
  /// that the source need not decode the image.
  virtual bool readsImagePixels() const { return true; }
};

/// LiDAR points projected into one camera, for the filter chain.
struct ProjectedPoints {
  std::vector<cv::Point2f> pixels;
  std::vector<float> depths;           ///< along the optical axis, metres
  std::vector<std::uint32_t> indices;  ///< index into the scan
  std::vector<std::uint8_t> keep;      ///< 1 = still a candidate for a label
};

class SEMESH_API ProjectionFilter : public Stage {
 public:
  ~ProjectionFilter() override;
  /// Adjusts a mask before points are looked up in it (e.g. erosion). Default: none.
  virtual void prepareMask(PanopticMask& /*mask*/) {}
  /// Clears keep[i] for points whose label would be unreliable.
  virtual void filter(const PanopticMask& mask, ProjectedPoints& points) = 0;
};

struct TransferInput {
  const OdometryOutput& scan;
  const std::vector<LabelledFrame>& frames;  ///< frames near the scan, with their masks
  const Odometry& odometry;
  const Calibration& calibration;
  const std::vector<ProjectionFilter*>& filters;
};

class SEMESH_API LabelTransfer : public Stage {
 public:
  ~LabelTransfer() override;
  /// Fills `out` with every point of the scan (same order), labelled where possible.
  virtual void transfer(const TransferInput& in, LabelledCloud& out) = 0;
  /// True when it labels points from camera frames (so that it can do nothing without).
  virtual bool needsCameras() const { return false; }
  /// False when it reads the frames' masks, stamps and cameras but not their pixels.
  virtual bool readsImagePixels() const { return true; }
};

class SEMESH_API Integrator : public Stage {
 public:
  ~Integrator() override;
  /// Fuses one scan (points in frame L, T_W_L its pose); adds changed blocks to `changed`.
  virtual void integrate(const LabelledCloud& points_L, const Eigen::Isometry3d& T_W_L,
                         SemanticMap& map, BlockIndexSet& changed) = 0;
  /// The map was read from a file (`--load-map`) before the first scan: rebuild whatever
  /// the integrator keeps beside it (e.g. which instance ids are taken).
  virtual void mapLoaded(const SemanticMap& /*map*/) {}
  /// After the last scan, before the final mesh: whatever the integrator settles once the
  /// input ends (e.g. folding instance fragments); adds the blocks it changed to `changed`.
  virtual void flush(SemanticMap& /*map*/, BlockIndexSet& /*changed*/) {}
};

class SEMESH_API Uncertainty : public Stage {
 public:
  ~Uncertainty() override;
  /// The scan just integrated (points in frame L, T_W_L its pose), for evidence that
  /// needs the points themselves (e.g. their local covariance); called before update().
  virtual void observe(const LabelledCloud& /*points_L*/, const Eigen::Isometry3d& /*T_W_L*/) {}
  /// Updates the scores it is due to update (this scan's integration changed `changed`)
  /// and adds every block whose scores it changed to `changed`, which the mesher gets
  /// next: a score changed in a block the mesher is not told about stays out of the mesh
  /// (e.g. scoring every 40 scans what was hit since, meshing every 10 what changed since).
  virtual void update(SemanticMap& map, BlockIndexSet& changed) = 0;
  /// After the last scan, before the stages finish: scores what still waits and adds
  /// those blocks to `changed` (the pipeline hands them to the mesher before it finishes).
  virtual void flush(SemanticMap& /*map*/, BlockIndexSet& /*changed*/) {}
};

/// A mesh vertex on a voxel edge the zero level crosses takes its voxel data (label,
/// instance, uncertainty scores) from the nearer end of the edge, the one with the
/// smaller |phi| (inside is phi < 0): `uncertainty` scores only the voxels read that way
/// (with `score_read_voxels_only`), so a mesher that reads others should say so.
class SEMESH_API Mesher : public Stage {
 public:
  ~Mesher() override;
  /// Re-meshes the changed blocks (incremental). The mesh after finish() must depend only
  /// on the final map, not on when update() was called: with no observer following the
  /// mesh, the pipeline calls it once, after the last scan, with every block changed.
  virtual void update(const SemanticMap& map, const BlockIndexSet& changed) = 0;
  /// The current whole mesh, welded across blocks (costly on a large map: the exporters
  /// ask for it once at the end; a live view should follow blocks instead).
  virtual const SemanticMesh& mesh() const = 0;
  /// The blocks whose triangles the last update() (or finish()) replaced, possibly with
  /// none; empty when that call meshed nothing (e.g. between `update_every` scans).
  virtual const std::vector<BlockIndex>& lastRemeshed() const;
  /// One block's current triangles, not welded to its neighbours' (vertices on a border
  /// appear in both blocks), without vertex normals (they need the neighbours; a viewer
  /// shades faces). False, with `out` cleared, when the block has none.
  virtual bool blockMesh(const BlockIndex& block, SemanticMesh& out) const;
};

struct ExportInput {
  const SemanticMesh* mesh = nullptr;  ///< null when the pipeline has no mesher
  const SemanticMap* map = nullptr;    ///< null when the pipeline has no integrator
  const std::vector<StampedPose>* trajectory = nullptr;
  std::string out_dir;
};

class SEMESH_API Exporter : public Stage {
 public:
  ~Exporter() override;
  /// Called before the run starts: fail here if the output cannot be written.
  virtual void prepare(const std::string& /*out_dir*/) {}
  virtual void write(const ExportInput& in) = 0;
};

/// What observers see after each scan.
struct ScanUpdate {
  Timestamp stamp = 0;
  std::size_t scan_number = 0;
  Eigen::Isometry3d T_W_I = Eigen::Isometry3d::Identity();
  const LabelledCloud* points_L = nullptr;
  const std::vector<LabelledFrame>* frames = nullptr;
  /// The mesher (null without one): lastRemeshed() / blockMesh() for what changed this
  /// scan, mesh() for the whole.
  const Mesher* mesher = nullptr;
  const BlockIndexSet* changed_blocks = nullptr;  ///< map blocks this scan's integration touched
  /// The run's stop request (Ctrl-C); an observer that blocks (a paused viewer) must
  /// return once it is true. Null when the run cannot be interrupted.
  const std::atomic<bool>* stop_requested = nullptr;
};

class SEMESH_API Observer : public Stage {
 public:
  ~Observer() override;
  virtual void onScan(const ScanUpdate& update) = 0;
  /// Called last, after the exporters and report.json have been written: a viewer may
  /// keep its window open here until the user closes it. `stop_requested` as in ScanUpdate.
  virtual void runEnded(const std::atomic<bool>* /*stop_requested*/) {}
  /// False when it never looks at ScanUpdate::frames' images.
  virtual bool readsImagePixels() const { return true; }
};

}  // namespace semesh
