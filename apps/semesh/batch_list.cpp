#include "batch_list.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <set>

#include <boost/filesystem.hpp>
#include <yaml-cpp/yaml.h>

#include "child_run.hpp"
#include "commands.hpp"
#include "semesh/errors.hpp"

namespace fs = boost::filesystem;

namespace semesh::cli {

const char* kBatchHelp =
    "The list, a YAML file (.yaml / .yml):\n"
    "    pipeline: ../configs/demo.yaml      # relative to the list file; --pipeline replaces it\n"
    "    variable: recording                 # the pipeline variable each path goes to (${recording})\n"
    "    set: [map.voxel_size=0.08]          # overrides of every run (optional)\n"
    "    jobs: 1                             # local: runs at once (optional)\n"
    "    recordings:\n"
    "      - /data/2026-03/hall              # a path: named by its last folder or file name\n"
    "      - {name: nave, path: /data/nave, set: [odometry.plugin=lidar_odometry]}\n"
    "      - {name: kitti00, set: [vars.sequence=/kitti/sequences/00]}   # no path: its settings say where\n"
    "  or any other file: one recording path a line (# comments), with --pipeline.\n"
    "  Relative paths resolve against the list file's folder; each run's output is DIR/<name>.\n";

namespace {

SourceLocation lineOf(const std::string& file, int line) { return SourceLocation{file, line, -1, ""}; }

std::string resolve(const BatchList& l, const std::string& path) {
  const fs::path p(path);
  return (p.is_absolute() ? p : fs::path(l.dir) / p).lexically_normal().string();
}

/// A name a folder can carry: letters, digits, '.', '-', '_'; anything else becomes '_'.
std::string folderName(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-' && c != '_') c = '_';
  return s;
}

/// The path's components, the last without its extension ("/d/hall_a.bag" -> d, hall_a).
std::vector<std::string> nameParts(const std::string& recording) {
  std::vector<std::string> parts;
  for (const auto& c : fs::path(recording))
    if (c != "/" && c != "." && !c.empty()) parts.push_back(c.string());
  if (!parts.empty() && fs::is_regular_file(recording)) parts.back() = fs::path(parts.back()).stem().string();
  return parts;
}

/// Names for the runs that have none: the last path component, or as many of the last
/// components as make it unique (a/rec and b/rec become a_rec and b_rec).
void nameRuns(BatchList& l, const std::vector<bool>& named) {
  std::vector<std::vector<std::string>> parts(l.runs.size());
  std::vector<std::size_t> depth(l.runs.size(), 1);
  auto nameAt = [&](std::size_t k) {
    std::string n;
    const auto& p = parts[k];
    for (std::size_t i = p.size() - std::min(depth[k], p.size()); i < p.size(); ++i) n += (n.empty() ? "" : "_") + p[i];
    return folderName(n);
  };
  for (std::size_t k = 0; k < l.runs.size(); ++k)
    if (!named[k]) {
      parts[k] = nameParts(l.runs[k].recording);
      if (parts[k].empty()) throw ConfigError(lineOf(l.file, l.runs[k].line), "cannot name a run after the path '" + l.runs[k].recording + "'");
    }
  for (bool changed = true; changed;) {
    changed = false;
    std::map<std::string, std::vector<std::size_t>> by_name;
    for (std::size_t k = 0; k < l.runs.size(); ++k) {
      if (!named[k]) l.runs[k].name = nameAt(k);
      by_name[l.runs[k].name].push_back(k);
    }
    for (const auto& [name, ks] : by_name) {
      if (ks.size() < 2) continue;
      for (std::size_t k : ks)
        if (!named[k] && depth[k] < parts[k].size()) {
          ++depth[k];
          changed = true;
        }
      if (!changed) {
        const std::string lines = " (lines " + std::to_string(l.runs[ks[0]].line) + " and " + std::to_string(l.runs[ks[1]].line) + ")";
        throw ConfigError(lineOf(l.file, l.runs[ks[1]].line),
                          named[ks[0]] && named[ks[1]] ? "two runs are named '" + name + "'" + lines + "; names must be unique"
                                                       : "two runs would be named '" + name + "'" + lines +
                                                             "; give them names (YAML list: {name: ..., path: ...})");
      }
    }
  }
}

void readYamlList(BatchList& l, std::vector<bool>& named) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(l.file);
  } catch (const YAML::Exception& e) {
    throw ConfigError(SourceLocation{l.file, e.mark.line + 1, e.mark.column + 1, ""}, "not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw ConfigError(lineOf(l.file, 1), "a YAML list needs 'recordings' (and 'pipeline', or --pipeline)");
  auto where = [&](const YAML::Node& n) { return SourceLocation{l.file, n.Mark().line + 1, n.Mark().column + 1, ""}; };
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key != "pipeline" && key != "variable" && key != "set" && key != "jobs" && key != "recordings")
      throw ConfigError(where(kv.first), "unknown key '" + key + "' (a list has pipeline, variable, set, jobs, recordings)");
  }
  try {
    if (root["pipeline"] && l.pipeline.empty()) l.pipeline = resolve(l, root["pipeline"].as<std::string>());
    if (root["variable"]) l.variable = root["variable"].as<std::string>();
    if (root["jobs"]) l.jobs = root["jobs"].as<int>();
    if (const YAML::Node s = root["set"]) {
      if (!s.IsSequence()) throw ConfigError(where(s), "'set' must be a list of stage.key=value");
      for (const auto& e : s) l.set.push_back(e.as<std::string>());
    }
  } catch (const YAML::Exception& e) {
    throw ConfigError(SourceLocation{l.file, e.mark.line + 1, e.mark.column + 1, ""}, e.msg);
  }
  const YAML::Node recs = root["recordings"];
  if (!recs || !recs.IsSequence() || recs.size() == 0) throw ConfigError(lineOf(l.file, 1), "'recordings' must be a non-empty list");
  for (const auto& item : recs) {
    BatchRun r;
    r.line = item.Mark().line + 1;
    bool has_name = false;
    if (item.IsScalar()) {
      r.recording = resolve(l, item.as<std::string>());
    } else if (item.IsMap()) {
      for (const auto& kv : item) {
        const std::string key = kv.first.as<std::string>();
        if (key != "name" && key != "path" && key != "set")
          throw ConfigError(where(kv.first), "unknown key '" + key + "' (a recording has name, path, set)");
      }
      if (item["path"]) r.recording = resolve(l, item["path"].as<std::string>());
      if (item["name"]) {
        r.name = item["name"].as<std::string>();
        has_name = true;
        if (r.name.empty() || r.name != folderName(r.name) || r.name == "." || r.name == ".." || r.name == "slurm")
          throw ConfigError(where(item["name"]), "name '" + r.name + "' must be a folder name of letters, digits, '.', '-', '_' (and not 'slurm')");
      }
      if (const YAML::Node s = item["set"]) {
        if (!s.IsSequence()) throw ConfigError(where(s), "'set' must be a list of stage.key=value");
        for (const auto& e : s) r.set.push_back(e.as<std::string>());
      }
      if (r.recording.empty() && r.set.empty()) throw ConfigError(where(item), "a recording needs a path or settings (set) that say where it is");
      if (r.recording.empty() && !has_name) throw ConfigError(where(item), "a recording without a path needs a name");
    } else {
      throw ConfigError(where(item), "a recording is a path or {name, path, set}");
    }
    l.runs.push_back(r);
    named.push_back(has_name);
  }
}

void readTextList(BatchList& l, std::vector<bool>& named) {
  std::ifstream in(l.file);
  int n = 0;
  for (std::string line; std::getline(in, line);) {
    ++n;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    const auto b = line.find_first_not_of(" \t\r"), e = line.find_last_not_of(" \t\r");
    if (b == std::string::npos) continue;
    BatchRun r;
    r.recording = resolve(l, line.substr(b, e - b + 1));
    r.line = n;
    l.runs.push_back(r);
    named.push_back(false);
  }
  if (l.runs.empty()) throw ConfigError(lineOf(l.file, -1), "lists no recordings (one path a line)");
}

/// The recording's size and modification time, one level deep for a folder: a recording
/// replaced under the same path is run again.
std::string recordingStamp(const std::string& path) {
  std::string s;
  boost::system::error_code ec;
  auto add = [&](const fs::path& p) {
    s += p.filename().string() + ' ' + std::to_string(fs::is_regular_file(p, ec) ? fs::file_size(p, ec) : 0) + ' ' +
         std::to_string(fs::last_write_time(p, ec)) + '\n';
  };
  if (path.empty()) return s;
  add(path);
  if (fs::is_directory(path, ec)) {
    std::vector<fs::path> entries(fs::directory_iterator(path, ec), fs::directory_iterator());
    std::sort(entries.begin(), entries.end());
    for (const auto& e : entries) add(e);
  }
  return s;
}

}  // namespace

BatchList readBatchList(const std::string& file, const BatchCommandLine& given) {
  BatchList l;
  l.file = file;
  if (!fs::is_regular_file(file)) throw ConfigError(lineOf(file, -1), "no such list file");
  l.dir = fs::absolute(fs::path(file)).parent_path().string();
  if (!given.pipeline.empty()) l.pipeline = fs::absolute(given.pipeline).lexically_normal().string();
  std::vector<bool> named;
  const std::string ext = fs::path(file).extension().string();
  if (ext == ".yaml" || ext == ".yml") readYamlList(l, named);
  else readTextList(l, named);
  if (!given.variable.empty()) l.variable = given.variable;
  l.set.insert(l.set.end(), given.set.begin(), given.set.end());
  if (l.pipeline.empty()) throw ConfigError(lineOf(file, -1), "names no pipeline: give --pipeline PIPELINE.yaml (or `pipeline:` in a YAML list)");
  if (!fs::is_regular_file(l.pipeline)) throw ConfigError(lineOf(file, -1), "its pipeline " + l.pipeline + " does not exist");
  std::map<std::string, int> seen;
  for (const BatchRun& r : l.runs) {
    if (r.recording.empty()) continue;
    if (!fs::exists(r.recording)) throw ConfigError(lineOf(file, r.line), "no such recording: " + r.recording);
    const std::string key = r.recording + "\n" + [&] { std::string s; for (const auto& x : r.set) s += x + "\n"; return s; }();
    if (seen.count(key))
      throw ConfigError(lineOf(file, r.line), "the recording " + r.recording + " is listed twice (also on line " + std::to_string(seen[key]) + ")");
    seen[key] = r.line;
  }
  nameRuns(l, named);
  return l;
}

std::vector<std::string> batchRunSettings(const BatchList& list, const BatchRun& run) {
  std::vector<std::string> s;
  if (!run.recording.empty()) s.push_back("vars." + list.variable + "=" + run.recording);
  s.insert(s.end(), list.set.begin(), list.set.end());
  s.insert(s.end(), run.set.begin(), run.set.end());
  return s;
}

std::string batchFingerprint(const BatchList& list, const BatchRun& run) {
  std::string text = pipelineFilesText(list.pipeline);
  for (const auto& s : batchRunSettings(list, run)) text += "\nS " + s;
  text += "\n" + recordingStamp(run.recording) + SEMESH_VERSION_STRING;
  return crcHex(text);
}

std::string batchRunDir(const std::string& out, const BatchRun& run) { return out + "/" + run.name; }
std::string batchResultFile(const std::string& out, const BatchRun& run) { return batchRunDir(out, run) + "/batch_result.json"; }

}  // namespace semesh::cli
