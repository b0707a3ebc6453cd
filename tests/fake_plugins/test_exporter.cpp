// Test exporter: writes what it was given (scans in the trajectory) to a text file, and
// an observer-like record of the camera frames each scan saw.
#include <boost/filesystem.hpp>
#include <fstream>

#include "semesh/plugin.hpp"

namespace {

using namespace semesh;

class TestExporter : public Exporter {
 public:
  explicit TestExporter(const StageInit& init) : file_(init.params.getString("file")), fail_(init.params.getBool("fail")) {}
  void prepare(const std::string& out_dir) override {
    // Appending: the probe must not destroy what a previous run wrote (as the real exporters).
    std::ofstream probe((boost::filesystem::path(out_dir) / file_).string(), std::ios::app);
    if (!probe) throw DataError(out_dir, "cannot write '" + file_ + "' there");
  }
  void write(const ExportInput& in) override {
    if (fail_) throw DataError(file_, "simulated failed export");
    std::ofstream f((boost::filesystem::path(in.out_dir) / file_).string());
    f << "poses " << (in.trajectory ? in.trajectory->size() : 0) << "\n";
  }

 private:
  std::string file_;
  bool fail_ = false;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::text("file", "test_export.txt", "output file name inside the run folder"),
          ParamSpec::boolean("fail", false, "write() throws instead of writing")};
}

}  // namespace

SEMESH_PLUGIN(TestExporter, "test_exporter", semesh::StageKind::Exporter, "records what reached the exporters", schema)
