// `semesh view FILE...`: meshes and clouds in a VTK window, or off screen into a PNG.
#include <cstdio>
#include <iostream>
#include <optional>

#include "commands.hpp"
#include "display.hpp"
#include "panel_window.hpp"
#include "semesh/errors.hpp"

namespace semesh::cli {

namespace {

const char* kViewUsage =
    "usage: semesh view FILE... [options]\n"
    "  shows meshes and clouds (.ply with any vertex properties, .pcd, .obj); several files\n"
    "  are shown side by side with linked cameras\n"
    "  --color MODE        label (default), instance, s_sem, s_geom, category, height, error\n"
    "                      (eval mesh's error clouds), rgb, or any per-vertex property name\n"
    "  --compare A B       side by side (the same as giving both files)\n"
    "  --screenshot PNG    render off screen into PNG and exit (no window; starts Xvfb when\n"
    "                      there is no display)\n"
    "  --camera PRESET     top, iso (default) or fit\n"
    "  --size WxH          picture / window size (default 1280x960)\n"
    "  --classes TABLE     class table for label names and colours (default ADE20K)\n"
    "  --range LO,HI       fixed range of a scalar colouring\n"
    "  --tau-sem X, --tau-geom X   category thresholds (default 0.5)\n"
    "  --point-size N      for clouds (default 2)\n"
    "  --no-legend\n"
    "  keys in the window: 1-8 colouring (in the order above), t/i/f camera, k screenshot\n";

ConfigError usageError(const std::string& message) {
  SourceLocation where;
  where.file = "command line";
  return ConfigError(where, message);
}

double parseNumber(const std::string& flag, const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  throw usageError(flag + ": '" + text + "' is not a number");
}

}  // namespace

int cmdView(const Args& args) {
  std::vector<std::string> files;
  std::string screenshot, classes_spec;
  view::PanelOptions options;
  options.offscreen = false;
  std::optional<ClassTable> classes;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw usageError("semesh view: " + a + " needs a value");
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kViewUsage, stdout);
      return kOk;
    } else if (a == "--color" || a == "--colour") {
      options.colour.mode = value();
    } else if (a == "--compare") {
      files.push_back(value());
      files.push_back(value());
    } else if (a == "--screenshot") {
      screenshot = value();
    } else if (a == "--camera") {
      options.camera = view::parseCameraPreset(value());
    } else if (a == "--size") {
      const std::string& s = value();
      int w = 0, h = 0;
      char extra = 0;
      if (std::sscanf(s.c_str(), "%dx%d%c", &w, &h, &extra) != 2 || w < 16 || h < 16 || w > 16384 || h > 16384)
        throw usageError("semesh view: --size '" + s + "' is not WIDTHxHEIGHT (16..16384)");
      options.width = w;
      options.height = h;
    } else if (a == "--classes") {
      classes = ClassTable::fromSpec(value());
    } else if (a == "--range") {
      const std::string& s = value();
      const auto comma = s.find(',');
      if (comma == std::string::npos) throw usageError("semesh view: --range '" + s + "' is not LO,HI");
      options.colour.range = std::make_pair(parseNumber("--range", s.substr(0, comma)), parseNumber("--range", s.substr(comma + 1)));
    } else if (a == "--tau-sem") {
      options.colour.tau_sem = parseNumber(a, value());
    } else if (a == "--tau-geom") {
      options.colour.tau_geom = parseNumber(a, value());
    } else if (a == "--point-size") {
      options.point_size = parseNumber(a, value());
    } else if (a == "--no-legend") {
      options.legend = false;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "semesh view: unknown option '%s'\n%s", a.c_str(), kViewUsage);
      return kUsage;
    } else {
      files.push_back(a);
    }
  }
  if (files.empty()) {
    std::fputs(kViewUsage, stderr);
    return kUsage;
  }
  if (classes) options.colour.classes = &*classes;
  std::vector<view::Panel> panels;
  for (const std::string& f : files) {
    view::Panel p;
    p.data = view::loadViewData(f);
    if (p.data.skipped_points) std::cerr << "semesh view: " << f << ": " << p.data.skipped_points << " points with non-finite coordinates left out\n";
    p.title = f;
    panels.push_back(std::move(p));
  }
  if (!screenshot.empty()) {
    view::renderToPng(std::move(panels), options, screenshot);
    std::cout << "wrote " << screenshot << "\n";
    return kOk;
  }
  const auto display = view::Display::acquire("semesh view", false);
  view::PanelWindow window(std::move(panels), options);
  window.interact();
  return kOk;
}

}  // namespace semesh::cli
