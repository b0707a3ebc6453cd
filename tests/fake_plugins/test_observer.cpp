// Test observer: records, per scan, its stamp and the stamps of the camera frames given to it.
#include <fstream>

#include "semesh/plugin.hpp"

namespace {

using namespace semesh;

class TestObserver : public Observer {
 public:
  explicit TestObserver(const StageInit& init) : file_(init.params.getPath("file")) {}
  void onScan(const ScanUpdate& u) override {
    std::ofstream f(file_, std::ios::app);
    f << u.stamp << ":" << u.points_L->size();
    for (const auto& fr : *u.frames) f << " " << fr.frame.stamp;
    f << "\n";
  }

 private:
  std::string file_;
};

std::vector<ParamSpec> schema() {
  return {ParamSpec::path("file", "", "where to append one line per scan").mandatory()};
}

}  // namespace

SEMESH_PLUGIN(TestObserver, "test_observer", semesh::StageKind::Observer, "records what observers see", schema)
