// Built with SEMESH_PLUGIN_ABI_OVERRIDE=0: the loader must refuse it with a clear message.
#include "semesh/plugin.hpp"

namespace {
class Nothing : public semesh::Observer {
 public:
  explicit Nothing(const semesh::StageInit&) {}
  void onScan(const semesh::ScanUpdate&) override {}
};
std::vector<semesh::ParamSpec> schema() { return {}; }
}  // namespace

SEMESH_PLUGIN(Nothing, "test_wrong_abi", semesh::StageKind::Observer, "an observer built for another ABI", schema)
