#include "semesh/viewer/panel_window.hpp"

#include <cstdio>
#include <iostream>

#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkObjectFactory.h>
#include <vtkPNGWriter.h>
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
    vtkSmartPointer<vtkRenderer> renderer;
    vtkSmartPointer<vtkPolyData> poly;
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
      if (v.legend) v.renderer->RemoveViewProp(v.legend);
      v.legend = options.legend ? makeLegend(colourings[i]) : nullptr;
      if (v.legend) v.renderer->AddViewProp(v.legend);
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
    v.renderer = vtkSmartPointer<vtkRenderer>::New();
    v.renderer->SetViewport(static_cast<double>(i) / n, 0, static_cast<double>(i + 1) / n, 1);
    v.renderer->SetBackground(0.12, 0.12, 0.14);
    v.renderer->AddActor(makeActor(v.poly, v.panel.data.triangles.empty(), options.point_size));
    v.renderer->AddViewProp(makeTitle(v.panel.title.empty() ? v.panel.data.source : v.panel.title));
    v.legend = options.legend ? makeLegend(c) : nullptr;
    if (v.legend) v.renderer->AddViewProp(v.legend);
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
}

PanelWindow::~PanelWindow() = default;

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
