// An observer plugin written outside the semesh tree: one CSV row per scan with its stamp,
// point count, share of labelled points and the platform position.
#include <fstream>

#include <boost/filesystem.hpp>
#include <semesh/plugin.hpp>

namespace {

class ScanStatsCsv : public semesh::Observer {
 public:
  explicit ScanStatsCsv(const semesh::StageInit& init) {
    const std::string name = init.params.getString("file");
    if (!init.out_dir.empty()) {
      boost::filesystem::create_directories(init.out_dir);
      out_.open((boost::filesystem::path(init.out_dir) / name).string());
      if (!out_) throw semesh::DataError(init.out_dir, "cannot write " + name);
      out_ << "stamp_ns,points,labelled_share,x,y,z\n";
    }
  }
  void onScan(const semesh::ScanUpdate& u) override {
    std::size_t labelled = 0;
    for (const auto& p : u.points_L->points) labelled += p.label != semesh::kNoLabel ? 1 : 0;
    const auto& t = u.T_W_I.translation();
    out_ << u.stamp << ',' << u.points_L->size() << ','
         << (u.points_L->empty() ? 0.0 : static_cast<double>(labelled) / u.points_L->size()) << ',' << t.x() << ','
         << t.y() << ',' << t.z() << '\n';
  }

 private:
  std::ofstream out_;
};

std::vector<semesh::ParamSpec> schema() {
  return {semesh::ParamSpec::text("file", "scan_stats.csv", "CSV file name inside the run folder")};
}

}  // namespace

SEMESH_PLUGIN(ScanStatsCsv, "scan_stats_csv", semesh::StageKind::Observer,
              "writes per-scan statistics as CSV (an out-of-tree example)", schema)
