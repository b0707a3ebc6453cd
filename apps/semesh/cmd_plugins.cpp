#include <cstdio>
#include <memory>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "semesh/host/plugin_registry.hpp"
#include "semesh/util/text_match.hpp"

namespace semesh::cli {

namespace {

std::string number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void printSchema(const PluginInfo& p) {
  std::cout << p.name << "  (" << stageName(p.kind) << ", pipeline key '" << stageKey(p.kind) << "')\n";
  std::cout << "  " << p.summary << "\n  file: " << p.file << "\n";
  for (const auto& f : p.shadowed_files) std::cout << "  (also found, not used: " << f << ")\n";
  if (p.schema.empty()) {
    std::cout << "  parameters: none\n";
    return;
  }
  std::cout << "  parameters:\n";
  for (const auto& s : p.schema) {
    std::cout << "    " << s.key << " (" << toString(s.type) << ")";
    if (s.required) std::cout << " required";
    else std::cout << " = " << s.default_yaml;
    if (s.min || s.max)
      std::cout << "  range [" << (s.min ? number(*s.min) : "-inf") << ", " << (s.max ? number(*s.max) : "inf") << "]";
    if (!s.choices.empty()) std::cout << "  one of: " << joinNames(s.choices, "|");
    std::cout << "\n        " << s.doc << "\n";
  }
}

int listPlugins(const std::string& name) {
  PluginRegistry registry;
  if (!name.empty()) {
    const PluginInfo* p = registry.find(name);
    if (!p) {
      std::vector<std::string> names;
      for (const auto* q : registry.all()) names.push_back(q->name);
      std::fprintf(stderr, "semesh: no plugin named '%s'%s; available: %s\n", name.c_str(),
                   didYouMean(name, names).c_str(), joinNames(names).c_str());
      return kUsage;
    }
    if (!p->rejected_because.empty()) {
      std::cout << p->name << ": unusable (" << p->file << "): " << p->rejected_because << "\n";
      return kFailed;
    }
    printSchema(*p);
    return kOk;
  }
  std::cout << "plugin search path:\n";
  for (const auto& d : registry.searchPath()) std::cout << "  " << d << "\n";
  for (StageKind kind : allStageKinds()) {
    std::cout << "\n" << stageName(kind) << " ('" << stageKey(kind) << "'):\n";
    bool any = false;
    for (const auto* p : registry.all()) {
      if (!p->descriptor || p->kind != kind) continue;
      any = true;
      std::cout << "  " << p->name << " - " << p->summary << "\n";
      for (const auto& s : p->schema)
        std::cout << "      " << s.key << " = " << (s.required ? std::string("(required)") : s.default_yaml) << "  " << s.doc << "\n";
    }
    if (!any) std::cout << "  (none)\n";
  }
  bool header = false;
  for (const auto* p : registry.all()) {
    if (p->descriptor) continue;
    if (!header) std::cout << "\nunusable plugins:\n";
    header = true;
    std::cout << "  " << p->name << " (" << p->file << "): " << p->rejected_because << "\n";
  }
  for (const auto& f : registry.loadFailures()) {
    if (!header) std::cout << "\nunusable plugins:\n";
    header = true;
    std::cout << "  " << f.first << ": " << f.second << "\n";
  }
  return kOk;
}

}  // namespace

void addPluginsCommand(CLI::App& app, Action& action) {
  auto name = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("plugins", "list plugins by stage, or one plugin's parameters");
  cmd->add_option("name", *name, "a plugin's name: its parameters, defaults and ranges")->type_name("NAME");
  cmd->callback([&action, name] { action = [name] { return listPlugins(*name); }; });
}

}  // namespace semesh::cli
