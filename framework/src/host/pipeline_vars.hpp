#pragma once
// Pipeline variables: a file's `vars: {recording: ../build/demo/recording}` and
// `${recording}` in any of its values, so that a pipeline names its recording folder once
// and a user (or an installed copy of the file) points it elsewhere with
// `--set vars.recording=DIR`.
#include <map>
#include <string>
#include <vector>

#include "semesh/params.hpp"

namespace semesh::detail {

struct VarOverride {
  std::string name;
  std::string value;  ///< a path: relative ones are already resolved against their origin
  SourceLocation where;
};

/// "vars.NAME=VALUE" as a variable override (relative VALUE resolved against `base_dir`);
/// false when `text` does not start with "vars.".
bool parseVarOverride(const std::string& text, const SourceLocation& where, const std::string& base_dir, VarOverride& out);

/// `text` (the YAML of `file`) with every `${name}` outside comments replaced by the
/// file's `vars` value, or by the last override of that name in `given`. Throws a
/// ConfigError naming the file and line for an unknown variable, a malformed `vars`
/// block, and naming the override's origin for a variable the file does not define.
/// `values` receives each variable's value, relative ones resolved against the file's folder.
std::string expandPipelineVars(const std::string& text, const std::string& file, const std::vector<VarOverride>& given,
                               std::map<std::string, std::string>& values);

/// An override's text with `${name}` replaced from `values` (what expandPipelineVars gave):
/// `--set odometry.path=${recording}/gt_trajectory.tum`, or a variant's `set:` entry.
std::string expandVarsInOverride(const std::string& text, const std::map<std::string, std::string>& values, const SourceLocation& where);

}  // namespace semesh::detail
