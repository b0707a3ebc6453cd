#pragma once
// One window of side-by-side panels (one per file) whose cameras are linked: the scene
// of `semesh view`, on screen or off screen, and the pictures beside `eval mesh` and
// `ablate` numbers.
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
  bool legend = true;
  bool offscreen = true;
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
  /// Renders and writes a PNG; throws DataError when the file cannot be written.
  void saveScreenshot(const std::string& png);
  /// On screen: runs the window until it is closed. Keys: 1-8 colouring (label, instance,
  /// s_sem, s_geom, category, height, error, rgb), t / i / f camera presets, k screenshot.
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
