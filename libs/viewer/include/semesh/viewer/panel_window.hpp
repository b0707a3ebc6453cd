#pragma once
// One window of side-by-side panels (one per file) whose cameras are linked: the scene
// of `semesh view`, on screen or off screen, and the pictures beside `eval mesh` and
// `ablate` numbers.
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "semesh/viewer/colouring.hpp"
#include "semesh/viewer/view_data.hpp"
#include "semesh/viewer/vtk_scene.hpp"

class vtkRenderWindow;

namespace semesh::view {

struct Panel {
  ViewData data;
  std::string title;  ///< shown in the panel's corner; "" = the file name
};

struct PanelOptions {
  int width = 1280, height = 960;  ///< the whole window
  CameraPreset camera = CameraPreset::Iso;
  ColourRequest colour;
  double point_size = 2.0;
  bool legend = true;  ///< in a strip of its own beside each panel: it never covers the geometry
  bool offscreen = true;
  /// Interior view: geometry above this height [m] is cut away (the ceiling of an indoor
  /// map); NaN: no cut. ceilingCut() gives the height that removes a map's ceiling.
  double cut_height = std::numeric_limits<double>::quiet_NaN();
  bool cut_ceiling = false;  ///< when no cut_height is given: cut at ceilingCut()
};


class PanelWindow {
 public:
  /// Colours every panel (throws DataError naming a file that lacks the property) and
  /// builds the scene. A display must exist (see Display).
  PanelWindow(std::vector<Panel> panels, const PanelOptions& options);
  ~PanelWindow();
  PanelWindow(const PanelWindow&) = delete;
  PanelWindow& operator=(const PanelWindow&) = delete;

  void setColourMode(const std::string& mode);
  void setCamera(CameraPreset preset);
  /// Cuts away what is above `height` in every panel (NaN: nothing).
  void setCut(double height);
  /// The height that removes the ceiling of the panels' union, flat or vaulted: 70 % of
  /// the way from its bottom to its top.
  double ceilingCut() const;
  double cut() const;
  /// Renders and writes a PNG; throws DataError when the file cannot be written.
  void saveScreenshot(const std::string& png);
  /// On screen: runs the window until it is closed. Keys: 1-8 colouring (label, instance,
  /// s_sem, s_geom, category, height, error, rgb), t / i / f camera presets, c ceiling cut
  /// on / off, [ and ] the cut lower / higher, k screenshot.
  void interact();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Renders off screen into a PNG, starting a private Xvfb when there is no display.
void renderToPng(std::vector<Panel> panels, const PanelOptions& options, const std::string& png);

/// Writes the render window's current image (shared by the viewers).
void writeWindowPng(vtkRenderWindow& window, const std::string& png);

}  // namespace semesh::view
