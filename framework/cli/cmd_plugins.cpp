#include <cstdio>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "semesh/plugin_registry.hpp"
#include "semesh/text_match.hpp"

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

}  // namespace

int cmdPlugins(const Args& args) {
  PluginRegistry registry;
  if (args.size() > 1 || (args.size() == 1 && args[0].rfind("-", 0) == 0)) {
    std::fprintf(stderr, "usage: semesh plugins [NAME]\n");
    return kUsage;
  }
  if (args.size() == 1) {
    const PluginInfo* p = registry.find(args[0]);
    if (!p) {
      std::vector<std::string> names;
      for (const auto* q : registry.all()) names.push_back(q->name);
      std::fprintf(stderr, "semesh: no plugin named '%s'%s; available: %s\n", args[0].c_str(),
                   didYouMean(args[0], names).c_str(), joinNames(names).c_str());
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

}  // namespace semesh::cli
