// The semesh command. The commands a run needs (run, validate, batch, remesh, plugins)
// are in this executable; the tools (sim, eval, bench, ablate, view, info) are in a
// module beside libsemesh, loaded only when one of them is asked for. The tools pull in
// VTK, PCL's I/O, Embree and OpenCV's image codecs: linked into the executable they cost
// every command, `semesh run` included, a fifth of a second of dynamic linking at start-up.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>

#include "commands.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/malloc_tuning.hpp"

#ifndef SEMESH_TOOLS_MODULE_FROM_BIN
#define SEMESH_TOOLS_MODULE_FROM_BIN "../lib/semesh/libsemesh_tools.so"
#endif

namespace {

bool isToolCommand(const std::string& cmd) {
  for (const char* tool : {"sim", "eval", "bench", "ablate", "view", "info"})
    if (cmd == tool) return true;
  return false;
}

/// Loads the tools module (its place relative to this executable is the same in the build
/// tree and an install) and hands it the command line.
int runToolCommand(int argc, char** argv) {
  boost::system::error_code ec;
  const boost::filesystem::path module =
      (boost::dll::program_location(ec).parent_path() / SEMESH_TOOLS_MODULE_FROM_BIN).lexically_normal();
  try {
    // Never unloaded: the tools' static objects and threads may outlive the call.
    static auto* library = new boost::dll::shared_library(
        module, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
    auto& entry = library->get<int(int, char**)>(SEMESH_TOOLS_ENTRY);
    return entry(argc, argv);
  } catch (const boost::system::system_error& e) {
    std::fprintf(stderr, "semesh: the '%s' command is in %s, which cannot be loaded: %s\n", argv[1],
                 module.string().c_str(), e.what());
    return semesh::cli::kFailed;
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace semesh::cli;
  semesh::tuneMallocForRuns(argv);  // first: it may start this program again
  if (argc < 2) {
    std::fputs(usageText(), stderr);
    return kUsage;
  }
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::fputs(usageText(), stdout);
    return kOk;
  }
  if (cmd == "--version") {
    std::puts("semesh " SEMESH_VERSION_STRING);
    return kOk;
  }
  if (isToolCommand(cmd)) return runToolCommand(argc, argv);
  return runCommandLine(argc, argv, {addRunCommands, addPluginsCommand, addBatchCommand, addRemeshCommand});
}
