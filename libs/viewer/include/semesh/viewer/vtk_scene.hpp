#pragma once
// ViewData and colours into VTK objects: poly data, actors, legends, camera presets.
#include <string>
#include <vector>

#include <vtkSmartPointer.h>

#include "semesh/viewer/colouring.hpp"
#include "semesh/viewer/view_data.hpp"

class vtkActor;
class vtkCamera;
class vtkPolyData;
class vtkProp;
class vtkRenderer;

namespace semesh::view {

/// top: straight down (-z), parallel projection, +y up in the picture; iso: from the
/// (-x, -y, +z) diagonal; fit: from -y, level. All frame the whole scene.
enum class CameraPreset { Top, Iso, Fit };
CameraPreset parseCameraPreset(const std::string& name);  ///< throws DataError on other names

/// The width of the strip beside a view that holds its legend, as a fraction of the view:
/// makeLegend places the legend to fill its renderer, which the viewers put in that strip.
constexpr double kLegendStrip = 0.24;

/// Points, triangles (or vertex cells for a cloud) and the colours as RGB point scalars.
vtkSmartPointer<vtkPolyData> makePolyData(const ViewData& data, const std::vector<Rgb>& colours);
/// Replaces the colours of poly data made by makePolyData.
void setColours(vtkPolyData& poly, const std::vector<Rgb>& colours);
vtkSmartPointer<vtkActor> makeActor(vtkPolyData* poly, bool is_cloud, double point_size);
/// A legend box of the categories or a scalar bar for a ramp; null when there is nothing.
vtkSmartPointer<vtkProp> makeLegend(const Colouring& colouring);
/// A line of text in the renderer's top-left corner.
vtkSmartPointer<vtkProp> makeTitle(const std::string& text);
/// Points the camera as the preset says and frames `bounds` (xmin, xmax, ymin, ...).
void placeCamera(vtkRenderer& renderer, const double bounds[6], CameraPreset preset);

}  // namespace semesh::view
