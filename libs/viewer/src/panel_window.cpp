#include "semesh/viewer/panel_window.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <iostream>

#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkObjectFactory.h>
#include <vtkMapper.h>
#include <vtkPNGWriter.h>
#include <vtkPlane.h>
#include <vtkPolyData.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkWindowToImageFilter.h>

#include "semesh/viewer/display.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/mesh_export.hpp"

namespace semesh::view {

void writeWindowPng(vtkRenderWindow& window, const std::string& png) {
  const std::string path = prepareOutputFile("", png);
  window.Render();
  auto grab = vtkSmartPointer<vtkWindowToImageFilter>::New();
  grab->SetInput(&window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  auto writer = vtkSmartPointer<vtkPNGWriter>::New();
  writer->SetFileName(path.c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  if (writer->GetErrorCode() != 0) throw DataError(path, "the PNG could not be written");
}

struct PanelWindow::Impl {
  struct View {
    Panel panel;
    vtkSmartPointer<vtkRenderer> renderer;         ///< the geometry and its title
    vtkSmartPointer<vtkRenderer> legend_renderer;  ///< the legend's strip, beside it
    vtkSmartPointer<vtkPolyData> poly;
    vtkSmartPointer<vtkActor> actor;
    vtkSmartPointer<vtkProp> legend;
  };
  PanelOptions options;
  std::vector<View> views;
  vtkSmartPointer<vtkRenderWindow> window;
  double bounds[6] = {0, 1, 0, 1, 0, 1};
  int screenshots = 0;

  void recolour(const std::string& mode) {
    ColourRequest req = options.colour;
    req.mode = mode;
    std::vector<Colouring> colourings;
    for (const View& v : views) colourings.push_back(colourVertices(v.panel.data, req));  // all or nothing
    options.colour.mode = mode;
    for (std::size_t i = 0; i < views.size(); ++i) {
      View& v = views[i];
      setColours(*v.poly, colourings[i].colours);
      if (v.legend) v.legend_renderer->RemoveViewProp(v.legend);
      v.legend = options.legend ? makeLegend(colourings[i]) : nullptr;
      if (v.legend) v.legend_renderer->AddViewProp(v.legend);
    }
  }

  void cutAt(double height) {
    options.cut_height = height;
    for (View& v : views) {
      vtkMapper* mapper = v.actor->GetMapper();
      mapper->RemoveAllClippingPlanes();
      if (std::isnan(height)) continue;
      auto plane = vtkSmartPointer<vtkPlane>::New();
      plane->SetOrigin(0, 0, height);
      plane->SetNormal(0, 0, -1);  // keeps the side the normal points to: below
      mapper->AddClippingPlane(plane);
    }
  }
};

PanelWindow::PanelWindow(std::vector<Panel> panels, const PanelOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  if (panels.empty()) throw DataError("semesh view", "nothing to show");
  m.window = vtkSmartPointer<vtkRenderWindow>::New();
  m.window->SetOffScreenRendering(options.offscreen ? 1 : 0);
  m.window->SetSize(options.width, options.height);
  m.window->SetWindowName("semesh view");
  vtkCamera* shared = nullptr;
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  const std::size_t n = panels.size();
  for (std::size_t i = 0; i < n; ++i) {
    Impl::View v;
    v.panel = std::move(panels[i]);
    const Colouring c = colourVertices(v.panel.data, options.colour);
    v.poly = makePolyData(v.panel.data, c.colours);
    // The legend gets a strip of the panel to itself, so no legend hides a mesh, however
    // many panels share the window.
    const double x0 = static_cast<double>(i) / n, x1 = static_cast<double>(i + 1) / n;
    const double split = options.legend ? x1 - kLegendStrip * (x1 - x0) : x1;
    v.renderer = vtkSmartPointer<vtkRenderer>::New();
    v.renderer->SetViewport(x0, 0, split, 1);
    v.renderer->SetBackground(0.12, 0.12, 0.14);
    v.actor = makeActor(v.poly, v.panel.data.triangles.empty(), options.point_size);
    v.renderer->AddActor(v.actor);
    v.renderer->AddViewProp(makeTitle(v.panel.title.empty() ? v.panel.data.source : v.panel.title));
    v.legend_renderer = vtkSmartPointer<vtkRenderer>::New();
    v.legend_renderer->SetViewport(split, 0, x1, 1);
    v.legend_renderer->SetBackground(0.09, 0.09, 0.11);
    v.legend = options.legend ? makeLegend(c) : nullptr;
    if (v.legend) v.legend_renderer->AddViewProp(v.legend);
    if (options.legend) m.window->AddRenderer(v.legend_renderer);
    // Linked cameras: every panel looks through the first panel's camera.
    if (!shared) shared = v.renderer->GetActiveCamera();
    else v.renderer->SetActiveCamera(shared);
    double b[6];
    v.poly->GetBounds(b);
    if (v.poly->GetNumberOfPoints() > 0)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], b[2 * k]);
        hi[k] = std::max(hi[k], b[2 * k + 1]);
      }
    m.window->AddRenderer(v.renderer);
    m.views.push_back(std::move(v));
  }
  for (int k = 0; k < 3; ++k) {
    m.bounds[2 * k] = lo[k] <= hi[k] ? lo[k] : 0;
    m.bounds[2 * k + 1] = lo[k] <= hi[k] ? hi[k] : 1;
  }
  setCamera(options.camera);
  m.cutAt(std::isnan(options.cut_height) && options.cut_ceiling ? ceilingCut() : options.cut_height);
}

PanelWindow::~PanelWindow() = default;

void PanelWindow::setCut(double height) { impl_->cutAt(height); }

double PanelWindow::cut() const { return impl_->options.cut_height; }

double PanelWindow::ceilingCut() const {
  const double lo = impl_->bounds[4], hi = impl_->bounds[5];
  // A dollhouse cut: the top 30 % of the height holds a flat ceiling and a vault alike
  // (the simulated hall's barrel vault starts at about 75 %), while walls, a gallery and
  // what stands on the floor stay.
  return lo + 0.7 * (hi - lo);
}

void PanelWindow::setColourMode(const std::string& mode) { impl_->recolour(mode); }

void PanelWindow::setCamera(CameraPreset preset) {
  // The camera is shared: placing it for the first renderer places it for all; each
  // renderer then frames the union of the panels' bounds.
  placeCamera(*impl_->views.front().renderer, impl_->bounds, preset);
  for (auto& v : impl_->views) v.renderer->ResetCameraClippingRange(impl_->bounds);
}

void PanelWindow::saveScreenshot(const std::string& png) { writeWindowPng(*impl_->window, png); }

namespace {

/// The trackball style with semesh's keys taken before VTK's own ('3' would be stereo).
class ViewKeys : public vtkInteractorStyleTrackballCamera {
 public:
  static ViewKeys* New();
  vtkTypeMacro(ViewKeys, vtkInteractorStyleTrackballCamera)
  PanelWindow* target = nullptr;
  int shots = 0;
  void OnChar() override {
    const char key = this->Interactor->GetKeyCode();
    try {
      if (key >= '1' && key <= '8') {
        const std::string& mode = colourModes()[static_cast<std::size_t>(key - '1')];
        target->setColourMode(mode);
        std::cout << "colouring: " << mode << std::endl;
      } else if (key == 't' || key == 'i' || key == 'f') {
        target->setCamera(key == 't' ? CameraPreset::Top : (key == 'i' ? CameraPreset::Iso : CameraPreset::Fit));
      } else if (key == 'c') {
        target->setCut(std::isnan(target->cut()) ? target->ceilingCut() : std::numeric_limits<double>::quiet_NaN());
        std::cout << (std::isnan(target->cut()) ? std::string("ceiling cut: off") : "ceiling cut at z = " + std::to_string(target->cut()) + " m")
                  << std::endl;
      } else if ((key == '[' || key == ']') && !std::isnan(target->cut())) {
        target->setCut(target->cut() + (key == '[' ? -0.25 : 0.25));
        std::cout << "ceiling cut at z = " << target->cut() << " m" << std::endl;
      } else if (key == 'k') {
        const std::string file = "semesh_view_" + std::to_string(++shots) + ".png";
        target->saveScreenshot(file);
        std::cout << "wrote " << file << std::endl;
      } else {
        vtkInteractorStyleTrackballCamera::OnChar();
        return;
      }
    } catch (const std::exception& e) {
      std::cerr << "semesh view: " << e.what() << std::endl;  // e.g. no s_geom: keep the last colouring
    }
    this->Interactor->Render();
  }
};
vtkStandardNewMacro(ViewKeys)

}  // namespace

void PanelWindow::interact() {
  auto interactor = vtkSmartPointer<vtkRenderWindowInteractor>::New();
  interactor->SetRenderWindow(impl_->window);
  auto style = vtkSmartPointer<ViewKeys>::New();
  style->target = this;
  interactor->SetInteractorStyle(style);
  impl_->window->Render();
  interactor->Initialize();
  interactor->Start();
}

void renderToPng(std::vector<Panel> panels, const PanelOptions& options, const std::string& png) {
  const std::string path = prepareOutputFile("", png);  // a bad path fails before a display is started
  const auto display = Display::acquire("off-screen rendering of " + path, true);
  PanelOptions o = options;
  o.offscreen = true;
  PanelWindow window(std::move(panels), o);
  window.saveScreenshot(path);
}

}  // namespace semesh::view
