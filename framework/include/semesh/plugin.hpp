#pragma once
// What a plugin library exports: one PluginDescriptor, through SEMESH_PLUGIN(...).
//
//   class MyIntegrator : public semesh::Integrator { ... explicit MyIntegrator(const semesh::StageInit&); };
//   static std::vector<semesh::ParamSpec> mySchema() { return {ParamSpec::real(...), ...}; }
//   SEMESH_PLUGIN(MyIntegrator, "my_integrator", semesh::StageKind::Integrator,
//                 "one-line summary", mySchema)
#include <memory>
#include <vector>

#include <boost/dll/alias.hpp>

#include "semesh/params.hpp"
#include "semesh/stages.hpp"

namespace semesh {

/// Bumped whenever a stage interface or the descriptor changes layout.
constexpr int kPluginAbiVersion = 11;  // 11: readsImagePixels, DataSource::setImagePixelsNeeded; 10: ClassInfo::facing; 7: Integrator::flush; 8: ClassInfo::thin, PlyWriter writes through AtomicFile; 9: DataSource::streams, Odometry::needsImu, LabelTransfer::needsCameras

struct PluginDescriptor {
  int abi_version;
  const char* name;
  StageKind kind;
  const char* summary;
  std::vector<ParamSpec> (*schema)();
  std::unique_ptr<Stage> (*create)(const StageInit& init);
};

}  // namespace semesh

/// The exported symbol's name, as the loader asks Boost.DLL for it.
#define SEMESH_PLUGIN_SYMBOL "semesh_plugin_descriptor"

#ifndef SEMESH_PLUGIN_ABI_OVERRIDE
#define SEMESH_PLUGIN_ABI_VALUE ::semesh::kPluginAbiVersion
#else
#define SEMESH_PLUGIN_ABI_VALUE SEMESH_PLUGIN_ABI_OVERRIDE  // tests build a mismatched plugin
#endif

#define SEMESH_PLUGIN(ClassName, NameString, Kind, Summary, SchemaFn)                          \
  namespace semesh_plugin_detail {                                                             \
  static std::unique_ptr<::semesh::Stage> create(const ::semesh::StageInit& init) {            \
    return std::make_unique<ClassName>(init);                                                  \
  }                                                                                            \
  static const ::semesh::PluginDescriptor descriptor{SEMESH_PLUGIN_ABI_VALUE, NameString, Kind, \
                                                     Summary, &SchemaFn, &create};             \
  const ::semesh::PluginDescriptor* describe() { return &descriptor; }                        \
  }                                                                                            \
  BOOST_DLL_ALIAS(semesh_plugin_detail::describe, semesh_plugin_descriptor)
