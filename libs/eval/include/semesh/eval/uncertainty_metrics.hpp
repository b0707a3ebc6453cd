#pragma once
// Where do uncertainty flags land? Distances from mesh vertices to ground-truth feature
// edges (creases and open boundaries: geometry; edges between classes: semantics), and
// how much more likely a flagged vertex is to lie near one than any vertex.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "semesh/mesh.hpp"

namespace semesh::eval {

struct FeatureEdges {
  std::vector<Eigen::Vector3f> crease_samples;    ///< creases and open boundaries, sampled
  std::vector<Eigen::Vector3f> boundary_samples;  ///< edges between faces of different classes
  std::size_t creases = 0, open_edges = 0, class_edges = 0;
};

/// Feature edges of a ground-truth mesh (vertices welded by position first): a crease
/// where the faces' normals differ by more than `crease_deg`, an open edge with one face,
/// a class edge between faces of different labels; each sampled every `spacing` metres.
FeatureEdges featureEdges(const SemanticMesh& gt, double crease_deg, double spacing);

struct FlagLocation {
  std::string name;        ///< "geometric" / "semantic"
  std::string selection;   ///< "s >= tau" or "top 5 %"
  std::size_t selected = 0;
  double share_selected_near = 0;  ///< of the selected vertices, the share within radius
  double share_all_near = 0;       ///< of all vertices, the share within radius
  double lift = 0;                 ///< share_selected_near / share_all_near
};

struct UncertaintyEvalOptions {
  double radius = 0.2;  ///< "near": within this distance of a feature (2 voxels at 0.1 m)
  double tau_sem = 0.5, tau_geom = 0.5;
  double top_share = 0.05;
  double crease_deg = 30;
  double spacing = 0.01;
};

std::vector<FlagLocation> evaluateFlagLocations(const SemanticMesh& mesh, const SemanticMesh& gt, const UncertaintyEvalOptions& o,
                                                FeatureEdges* edges_out = nullptr);

nlohmann::json toJson(const std::vector<FlagLocation>& rows, const FeatureEdges& edges, const UncertaintyEvalOptions& o);
std::string toMarkdown(const std::vector<FlagLocation>& rows);

}  // namespace semesh::eval
