// Declares itself an integrator but creates an observer: the loader must say so.
#include "semesh/plugin.hpp"

namespace {
class NotAnIntegrator : public semesh::Observer {
 public:
  explicit NotAnIntegrator(const semesh::StageInit&) {}
  void onScan(const semesh::ScanUpdate&) override {}
};
std::vector<semesh::ParamSpec> schema() { return {}; }
}  // namespace

SEMESH_PLUGIN(NotAnIntegrator, "test_liar", semesh::StageKind::Integrator, "claims the wrong interface", schema)
