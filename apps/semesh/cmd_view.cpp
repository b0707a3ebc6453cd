// `semesh view FILE...`: meshes and clouds in a VTK window, or off screen into a PNG.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <limits>
#include <optional>

#include "commands.hpp"
#include "semesh/viewer/display.hpp"
#include "semesh/viewer/panel_window.hpp"
#include "semesh/errors.hpp"

namespace semesh::cli {

namespace {

ConfigError usageError(const std::string& message) {
  SourceLocation where;
  where.file = "command line";
  return ConfigError(where, message);
}

double parseNumber(const std::string& flag, const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw usageError(flag + ": '" + text + "' is not a number");
}

struct ViewArgs {
  std::vector<std::string> files, compare;
  std::string screenshot, colour = "label", camera = "iso", size = "1280x960", classes, range;
  double tau_sem = 0.5, tau_geom = 0.5, point_size = 2;
  bool no_legend = false, cut_ceiling = false;
  double cut = std::numeric_limits<double>::quiet_NaN();
  bool colour_given = false;  ///< --color was on the command line
};

int view(const ViewArgs& a) {
  std::vector<std::string> files = a.files;
  files.insert(files.end(), a.compare.begin(), a.compare.end());
  const std::string& screenshot = a.screenshot;
  view::PanelOptions options;
  options.offscreen = false;
  options.colour.mode = a.colour;
  options.colour.fall_back = !a.colour_given;
  options.camera = view::parseCameraPreset(a.camera);
  {
    int w = 0, h = 0;
    char extra = 0;
    if (std::sscanf(a.size.c_str(), "%dx%d%c", &w, &h, &extra) != 2 || w < 16 || h < 16 || w > 16384 || h > 16384)
      throw usageError("semesh view: --size '" + a.size + "' is not WIDTHxHEIGHT (16..16384)");
    options.width = w;
    options.height = h;
  }
  std::optional<ClassTable> classes;
  if (!a.classes.empty()) classes = ClassTable::fromSpec(a.classes);
  if (!a.range.empty()) {
    const auto comma = a.range.find(',');
    if (comma == std::string::npos) throw usageError("semesh view: --range '" + a.range + "' is not LO,HI");
    options.colour.range = std::make_pair(parseNumber("--range", a.range.substr(0, comma)), parseNumber("--range", a.range.substr(comma + 1)));
  }
  options.colour.tau_sem = a.tau_sem;
  options.colour.tau_geom = a.tau_geom;
  options.point_size = a.point_size;
  options.legend = !a.no_legend;
  options.cut_ceiling = a.cut_ceiling;
  options.cut_height = a.cut;
  if (classes) options.colour.classes = &*classes;
  std::vector<view::Panel> panels;
  for (const std::string& f : files) {
    view::Panel p;
    p.data = view::loadViewData(f);
    if (p.data.skipped_points) std::cerr << "semesh view: " << f << ": " << p.data.skipped_points << " points with non-finite coordinates left out\n";
    p.title = f;
    const std::string shown = view::effectiveMode(p.data, options.colour);
    if (shown != options.colour.mode)
      std::cerr << "semesh view: " << f << " has no per-vertex '" << options.colour.mode << "': coloured by " << shown
                << " (--color chooses)\n";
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

}  // namespace

void addViewCommand(CLI::App& app, Action& action) {
  auto v = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand(
      "view",
      "show meshes and clouds (.ply with any vertex properties, .pcd, .obj); several files are shown side by side\n"
      "with linked cameras. Keys in the window: 1-8 colouring (in the order of --color), t/i/f camera, c ceiling cut (interior view), [/] move\nthe cut, k screenshot");
  cmd->add_option("files", v->files, "meshes and clouds")->type_name("FILE...");
  cmd->add_option("--compare", v->compare, "side by side (the same as giving both files)")->expected(2)->type_name("A B");
  CLI::Option* colour = cmd->add_option("--color,--colour", v->colour,
                  "label, instance, s_sem, s_geom, category, height, error (eval mesh's error clouds), rgb, or any per-vertex\n"
                  "property name")
      ->capture_default_str()->type_name("MODE");
  cmd->add_option("--screenshot", v->screenshot, "render off screen into PNG and exit (no window; starts Xvfb when there is no display)")
      ->type_name("PNG");
  cmd->add_option("--camera", v->camera, "camera preset")->check(CLI::IsMember({"top", "iso", "fit"}))->capture_default_str();
  cmd->add_option("--size", v->size, "picture / window size")->capture_default_str()->type_name("WxH");
  cmd->add_option("--classes", v->classes, "class table for label names and colours (default ADE20K)")->type_name("TABLE");
  cmd->add_option("--range", v->range, "fixed range of a scalar colouring")->type_name("LO,HI");
  cmd->add_option("--tau-sem", v->tau_sem, "semantic category threshold")->check(finiteIn(0, 1))->capture_default_str();
  cmd->add_option("--tau-geom", v->tau_geom, "geometric category threshold")->check(finiteIn(0, 1))->capture_default_str();
  cmd->add_option("--point-size", v->point_size, "point size for clouds")->check(finiteIn(0.1, 100))->capture_default_str();
  cmd->add_flag("--no-legend", v->no_legend, "no legend or colour bar");
  cmd->add_flag("--cut-ceiling", v->cut_ceiling, "interior view: cut away the ceiling (the top 30 % of the height, flat ceilings and "
                                                 "vaults alike); key c in the window, [ and ] move the cut");
  cmd->add_option("--cut", v->cut, "interior view: cut away what is above this height [m]")->check(finiteIn(-1e6, 1e6))->type_name("Z");
  cmd->callback([&action, v, colour] {
    if (v->files.empty() && v->compare.empty()) throw CLI::RequiredError("FILE... or --compare A B");
    v->colour_given = colour->count() > 0;
    action = [v] { return view(*v); };
  });
}

}  // namespace semesh::cli
