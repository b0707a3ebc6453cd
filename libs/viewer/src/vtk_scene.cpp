#include "semesh/viewer/vtk_scene.hpp"

#include <algorithm>
#include <cmath>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkLegendBoxActor.h>
#include <vtkLookupTable.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include "semesh/errors.hpp"

namespace semesh::view {

CameraPreset parseCameraPreset(const std::string& name) {
  if (name == "top") return CameraPreset::Top;
  if (name == "iso") return CameraPreset::Iso;
  if (name == "fit") return CameraPreset::Fit;
  throw DataError("--camera", "'" + name + "' is not a camera preset (top, iso or fit)");
}

vtkSmartPointer<vtkPolyData> makePolyData(const ViewData& data, const std::vector<Rgb>& colours) {
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(static_cast<vtkIdType>(data.points.size()));
  for (std::size_t i = 0; i < data.points.size(); ++i)
    points->SetPoint(static_cast<vtkIdType>(i), data.points[i].x(), data.points[i].y(), data.points[i].z());
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  if (data.triangles.empty()) {
    cells->AllocateExact(static_cast<vtkIdType>(data.points.size()), static_cast<vtkIdType>(data.points.size()));
    for (std::size_t i = 0; i < data.points.size(); ++i) {
      const vtkIdType id = static_cast<vtkIdType>(i);
      cells->InsertNextCell(1, &id);
    }
    poly->SetVerts(cells);
  } else {
    cells->AllocateExact(static_cast<vtkIdType>(data.triangles.size()), static_cast<vtkIdType>(3 * data.triangles.size()));
    for (const auto& t : data.triangles) {
      const vtkIdType ids[3] = {t[0], t[1], t[2]};
      cells->InsertNextCell(3, ids);
    }
    poly->SetPolys(cells);
  }
  setColours(*poly, colours);
  return poly;
}

void setColours(vtkPolyData& poly, const std::vector<Rgb>& colours) {
  auto rgb = vtkSmartPointer<vtkUnsignedCharArray>::New();
  rgb->SetName("colours");
  rgb->SetNumberOfComponents(3);
  rgb->SetNumberOfTuples(static_cast<vtkIdType>(colours.size()));
  for (std::size_t i = 0; i < colours.size(); ++i)
    for (int k = 0; k < 3; ++k) rgb->SetValue(static_cast<vtkIdType>(3 * i + static_cast<std::size_t>(k)), colours[i][static_cast<std::size_t>(k)]);
  poly.GetPointData()->SetScalars(rgb);
  poly.Modified();
}

vtkSmartPointer<vtkActor> makeActor(vtkPolyData* poly, bool is_cloud, double point_size) {
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  mapper->SetColorModeToDirectScalars();
  mapper->ScalarVisibilityOn();
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  if (is_cloud) actor->GetProperty()->SetPointSize(static_cast<float>(point_size));
  // Both sides lit: marching-cubes surfaces are seen from behind too (walls from outside).
  actor->GetProperty()->SetAmbient(0.25);
  actor->GetProperty()->SetDiffuse(0.8);
  return actor;
}

namespace {

/// A filled square: the legend's colour swatch.
vtkSmartPointer<vtkPolyData> swatch() {
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->InsertNextPoint(0, 0, 0);
  points->InsertNextPoint(1, 0, 0);
  points->InsertNextPoint(1, 1, 0);
  points->InsertNextPoint(0, 1, 0);
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  const vtkIdType ids[4] = {0, 1, 2, 3};
  cells->InsertNextCell(4, ids);
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(cells);
  return poly;
}

}  // namespace

vtkSmartPointer<vtkProp> makeLegend(const Colouring& c) {
  if (c.scalar) {
    auto lut = vtkSmartPointer<vtkLookupTable>::New();
    lut->SetNumberOfTableValues(256);
    for (int i = 0; i < 256; ++i) {
      const Rgb rgb = scalarRamp(i / 255.0);
      lut->SetTableValue(i, rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0, 1.0);
    }
    lut->SetRange(c.lo, c.hi > c.lo ? c.hi : c.lo + 1);
    lut->Build();
    auto bar = vtkSmartPointer<vtkScalarBarActor>::New();
    bar->SetLookupTable(lut);
    bar->SetTitle(c.title.c_str());
    bar->SetNumberOfLabels(5);
    // Placed in the legend's own strip (normalized viewport of its renderer).
    bar->SetPosition(0.15, 0.08);
    bar->SetWidth(0.5);
    bar->SetHeight(0.84);
    return bar;
  }
  if (c.legend.empty()) return nullptr;
  auto box = vtkSmartPointer<vtkLegendBoxActor>::New();
  const vtkSmartPointer<vtkPolyData> square = swatch();
  const int rows = static_cast<int>(c.legend.size()) + (c.more ? 1 : 0);
  box->SetNumberOfEntries(rows);
  for (int i = 0; i < static_cast<int>(c.legend.size()); ++i) {
    const auto& [name, rgb] = c.legend[static_cast<std::size_t>(i)];
    double colour[3] = {rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0};
    box->SetEntry(i, square.Get(), name.c_str(), colour);
  }
  if (c.more) {
    double grey[3] = {0.8, 0.8, 0.8};
    box->SetEntry(rows - 1, square.Get(), ("... " + std::to_string(c.more) + " more").c_str(), grey);
  }
  box->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  const double height = std::min(0.9, 0.035 * rows);
  box->GetPositionCoordinate()->SetValue(0.03, 0.97 - height);
  box->GetPosition2Coordinate()->SetValue(0.94, height);
  box->UseBackgroundOn();
  box->SetBackgroundColor(0.1, 0.1, 0.12);
  box->SetBackgroundOpacity(0.8);
  return box;
}

vtkSmartPointer<vtkProp> makeTitle(const std::string& text) {
  auto t = vtkSmartPointer<vtkTextActor>::New();
  t->SetInput(text.c_str());
  t->GetTextProperty()->SetFontSize(16);
  t->GetTextProperty()->SetColor(0.95, 0.95, 0.95);
  t->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  t->GetPositionCoordinate()->SetValue(0.01, 0.95);
  return t;
}

void placeCamera(vtkRenderer& renderer, const double bounds[6], CameraPreset preset) {
  vtkCamera* cam = renderer.GetActiveCamera();
  const double c[3] = {(bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2, (bounds[4] + bounds[5]) / 2};
  double dir[3] = {0, 0, 1}, up[3] = {0, 1, 0};
  if (preset == CameraPreset::Iso) {
    dir[0] = -1, dir[1] = -1, dir[2] = 1;
    up[0] = 0, up[1] = 0, up[2] = 1;
  } else if (preset == CameraPreset::Fit) {
    dir[0] = 0, dir[1] = -1, dir[2] = 0;
    up[0] = 0, up[1] = 0, up[2] = 1;
  }
  cam->SetFocalPoint(c);
  cam->SetPosition(c[0] + dir[0], c[1] + dir[1], c[2] + dir[2]);
  cam->SetViewUp(up);
  cam->SetParallelProjection(preset == CameraPreset::Top);
  renderer.ResetCamera(const_cast<double*>(bounds));
  if (preset == CameraPreset::Top) {
    // ResetCamera fits the bounding sphere; straight down the box itself fits tighter.
    const double aspect = std::max(1e-3, renderer.GetTiledAspectRatio());
    const double half_w = (bounds[1] - bounds[0]) / 2, half_h = (bounds[3] - bounds[2]) / 2;
    const double scale = 1.05 * std::max(half_h, half_w / aspect);
    if (scale > 0) cam->SetParallelScale(scale);
  }
  renderer.ResetCameraClippingRange(const_cast<double*>(bounds));
}

}  // namespace semesh::view
