// The tools module: the commands that need VTK, PCL's I/O, Embree or OpenCV's image codecs,
// loaded by the semesh executable only when one of them is run (main.cpp says why).
#include "commands.hpp"

extern "C" __attribute__((visibility("default"))) int semesh_tools_main(int argc, char** argv) {
  using namespace semesh::cli;
  return runCommandLine(argc, argv, {addSimCommand, addEvalCommands, addBenchCommands, addAblateCommand, addViewCommand, addInfoCommand});
}
