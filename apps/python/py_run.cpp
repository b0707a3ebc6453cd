// semesh._run: a pipeline run as `semesh run` does it, from Python. The package's run()
// (semesh/__init__.py) turns a dict into a pipeline file, picks the output folder, loads
// the map back and shapes the result.
#include <signal.h>

#include <atomic>
#include <fstream>
#include <sstream>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "py_map.hpp"
#include "semesh/errors.hpp"
#include "semesh/host/config.hpp"
#include "semesh/host/pipeline.hpp"
#include "semesh/log.hpp"
#include "semesh/util/trajectory.hpp"

namespace semesh::py {

namespace {

std::atomic<bool> g_stop{false};

extern "C" void onInterrupt(int) {
  // Once: finish the scan and export, as the command line does. Twice: the signal's own
  // default (the process ends), as a second Ctrl-C ends `semesh run`.
  if (g_stop.exchange(true)) {
    signal(SIGINT, SIG_DFL);
    raise(SIGINT);
  }
}

/// Ctrl-C while a run is under way (the GIL released, Python's own handler cannot run):
/// the run's stop flag; Python's handler is put back afterwards.
class StopOnInterrupt {
 public:
  StopOnInterrupt() {
    g_stop = false;
    struct sigaction a {};
    a.sa_handler = onInterrupt;
    sigemptyset(&a.sa_mask);
    sigaction(SIGINT, &a, &previous_);
  }
  ~StopOnInterrupt() { sigaction(SIGINT, &previous_, nullptr); }

 private:
  struct sigaction previous_ {};
};

/// A TUM trajectory file as K x 8 (t, tx, ty, tz, qx, qy, qz, qw).
pyb::array_t<double> trajectoryArray(const std::string& tum) {
  std::vector<StampedPose> poses;
  if (std::ifstream(tum).good()) poses = readTumTrajectory(tum);
  pyb::array_t<double> a({static_cast<pyb::ssize_t>(poses.size()), pyb::ssize_t{8}});
  auto o = a.mutable_unchecked<2>();
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const Eigen::Quaterniond q(poses[k].T_W_I.rotation());
    const Eigen::Vector3d t = poses[k].T_W_I.translation();
    const double row[8] = {toSeconds(poses[k].stamp), t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
    for (int c = 0; c < 8; ++c) o(static_cast<pyb::ssize_t>(k), c) = row[c];
  }
  return a;
}

pyb::dict run(const std::string& pipeline_file, const std::string& base_dir, const std::vector<std::string>& overrides,
              const std::string& out_dir, bool quiet, bool progress, const std::string& save_map) {
  const LogLevel level = logLevel();
  if (quiet) setLogLevel(LogLevel::Warn);
  struct RestoreLevel {
    LogLevel l;
    ~RestoreLevel() { setLogLevel(l); }
  } restore{level};
  const PipelineConfig cfg = loadPipelineConfigAt(pipeline_file, base_dir, overrides);
  Pipeline p = buildPipeline(cfg, registry(), out_dir);
  RunOptions opt;
  opt.out_dir = out_dir;
  opt.progress_on_terminal = progress && !quiet;
  opt.interrupt = &g_stop;
  opt.save_map = save_map;
  RunResult result;
  {
    const StopOnInterrupt stop;
    pyb::gil_scoped_release unlocked;
    runPipeline(p, opt, result);
  }
  pyb::dict d;
  if (!quiet) pyb::print(formatSummary(result, out_dir, false), pyb::arg("end") = "");
  d["interrupted"] = result.interrupted;
  d["scans"] = result.scans_processed;
  d["mesh"] = p.mesher ? pyb::object(meshArrays(SemanticMesh(p.mesher->mesh()))) : pyb::object(pyb::none());
  d["trajectory"] = trajectoryArray(out_dir + "/trajectory.tum");
  std::ifstream report(out_dir + "/report.json");
  std::stringstream text;
  text << report.rdbuf();
  d["report"] = toPython(nlohmann::json::parse(text.str(), nullptr, false));
  // The map back, fused into further by this pipeline's own integrator.
  if (!save_map.empty() && std::ifstream(save_map).good())
    d["map"] = pyb::cast(Map::loadForRun(save_map, cfg));
  else
    d["map"] = pyb::none();
  return d;
}

}  // namespace

/// A trajectory file (TUM or KITTI, as trajectory_file reads it) as stamps [ns] and K x 4 x 4
/// poses: the same doubles the pipeline's trajectory_file would hand on.
pyb::tuple readTrajectoryArrays(const std::string& path, const std::string& format, const std::string& times) {
  const TrajectoryFormat f = format == "tum" ? TrajectoryFormat::Tum : format == "kitti" ? TrajectoryFormat::Kitti : TrajectoryFormat::Auto;
  const std::vector<StampedPose> poses = readTrajectory(path, f, times, "times");
  pyb::array_t<std::int64_t> stamps(static_cast<pyb::ssize_t>(poses.size()));
  pyb::array_t<double> T({static_cast<pyb::ssize_t>(poses.size()), pyb::ssize_t{4}, pyb::ssize_t{4}});
  auto s = stamps.mutable_unchecked<1>();
  auto t = T.mutable_unchecked<3>();
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const auto i = static_cast<pyb::ssize_t>(k);
    s(i) = poses[k].stamp;
    const Eigen::Matrix4d M = poses[k].T_W_I.matrix();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) t(i, r, c) = M(r, c);
  }
  return pyb::make_tuple(stamps, T);
}

void addRun(pyb::module_& m) {
  m.def("_read_trajectory", &readTrajectoryArrays, pyb::arg("path"), pyb::arg("format"), pyb::arg("times"));
  m.def("_run", &run, pyb::arg("pipeline_file"), pyb::arg("base_dir"), pyb::arg("overrides"), pyb::arg("out_dir"), pyb::arg("quiet"),
        pyb::arg("progress"), pyb::arg("save_map"));
}

}  // namespace semesh::py
