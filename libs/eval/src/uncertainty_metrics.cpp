#include "semesh/eval/uncertainty_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <unordered_map>

#include "semesh/eval/mesh_metrics.hpp"

namespace semesh::eval {

FeatureEdges featureEdges(const SemanticMesh& gt, double crease_deg, double spacing) {
  // Weld by position (1e-5 m): ground-truth meshes are often triangle soups.
  std::unordered_map<std::uint64_t, std::uint32_t> weld;
  std::vector<std::uint32_t> id(gt.vertices.size());
  auto q = [](float v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::llround(v * 1e5)) + (1ll << 40)) & 0x1FFFFFFFFFFull; };
  for (std::size_t i = 0; i < gt.vertices.size(); ++i) {
    const auto& v = gt.vertices[i];
    const std::uint64_t k = q(v.x) * 1000003ull ^ q(v.y) * 998244353ull ^ q(v.z);
    id[i] = weld.try_emplace(k, static_cast<std::uint32_t>(i)).first->second;
  }
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::uint32_t>> faces_of;
  std::vector<Eigen::Vector3f> normal(gt.faces.size());
  for (std::size_t f = 0; f < gt.faces.size(); ++f) {
    const auto& t = gt.faces[f];
    const Eigen::Vector3f a = gt.vertices[t[0]].getVector3fMap(), b = gt.vertices[t[1]].getVector3fMap(), c = gt.vertices[t[2]].getVector3fMap();
    normal[f] = (b - a).cross(c - a).normalized();
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t u = id[t[static_cast<std::size_t>(k)]], w = id[t[static_cast<std::size_t>((k + 1) % 3)]];
      if (u != w) faces_of[std::minmax(u, w)].push_back(static_cast<std::uint32_t>(f));
    }
  }
  FeatureEdges out;
  const double cos_crease = std::cos(crease_deg * M_PI / 180.0);
  auto sample = [&](std::uint32_t u, std::uint32_t w, std::vector<Eigen::Vector3f>& into) {
    const Eigen::Vector3f a = gt.vertices[u].getVector3fMap(), b = gt.vertices[w].getVector3fMap();
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing)));
    for (int i = 0; i <= n; ++i) into.push_back(a + (b - a) * (static_cast<float>(i) / n));
  };
  for (const auto& [edge, faces] : faces_of) {
    bool crease = faces.size() == 1, classes = false;
    if (faces.size() == 1) ++out.open_edges;
    for (std::size_t i = 0; i < faces.size(); ++i)
      for (std::size_t j = i + 1; j < faces.size(); ++j) {
        // Unoriented: the ground truth's winding need not be consistent.
        if (std::abs(normal[faces[i]].dot(normal[faces[j]])) < cos_crease) crease = true;
        if (gt.face_label[faces[i]] != gt.face_label[faces[j]]) classes = true;
      }
    if (crease && faces.size() > 1) ++out.creases;
    if (crease) sample(edge.first, edge.second, out.crease_samples);
    if (classes) {
      ++out.class_edges;
      sample(edge.first, edge.second, out.boundary_samples);
    }
  }
  return out;
}

namespace {

std::vector<float> distancesTo(const SemanticMesh& mesh, const std::vector<Eigen::Vector3f>& targets) {
  std::vector<SamplePoint> q, t;
  for (const auto& v : mesh.vertices) q.push_back({v.getVector3fMap(), 0});
  for (const auto& p : targets) t.push_back({p, 0});
  std::vector<float> d;
  std::vector<std::uint32_t> idx;
  nearestNeighbours(q, t, d, idx);
  return d;
}

FlagLocation locate(const std::string& name, const std::string& selection, const std::vector<bool>& selected, const std::vector<float>& d,
                    double radius) {
  FlagLocation r;
  r.name = name;
  r.selection = selection;
  std::size_t near_all = 0, near_sel = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const bool near = d[i] <= radius;
    near_all += near;
    if (selected[i]) {
      ++r.selected;
      near_sel += near;
    }
  }
  r.share_all_near = d.empty() ? 0 : static_cast<double>(near_all) / static_cast<double>(d.size());
  r.share_selected_near = r.selected ? static_cast<double>(near_sel) / static_cast<double>(r.selected) : 0;
  r.lift = r.share_all_near > 0 ? r.share_selected_near / r.share_all_near : 0;
  return r;
}

}  // namespace

std::vector<FlagLocation> evaluateFlagLocations(const SemanticMesh& mesh, const SemanticMesh& gt, const UncertaintyEvalOptions& o,
                                                FeatureEdges* edges_out) {
  const FeatureEdges edges = featureEdges(gt, o.crease_deg, o.spacing);
  const std::vector<float> d_geom = distancesTo(mesh, edges.crease_samples), d_sem = distancesTo(mesh, edges.boundary_samples);
  std::vector<FlagLocation> rows;
  auto both = [&](const std::string& name, auto score, double tau, const std::vector<float>& d) {
    std::vector<float> s;
    for (const auto& v : mesh.vertices) s.push_back(score(v));
    std::vector<bool> at_tau(s.size()), top(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) at_tau[i] = s[i] >= tau;
    std::vector<float> sorted = s;
    std::sort(sorted.begin(), sorted.end(), std::greater<float>());
    const float cut = sorted.empty() ? 1.0f : sorted[std::min(sorted.size() - 1, static_cast<std::size_t>(o.top_share * sorted.size()))];
    for (std::size_t i = 0; i < s.size(); ++i) top[i] = s[i] > cut || (s[i] == cut && cut > 0);
    char sel[64];
    std::snprintf(sel, sizeof sel, "s >= %.2f", tau);
    rows.push_back(locate(name, sel, at_tau, d, o.radius));
    std::snprintf(sel, sizeof sel, "top %.0f %%", 100 * o.top_share);
    rows.push_back(locate(name, sel, top, d, o.radius));
  };
  both("geometric (near creases and open edges)", [](const MeshVertex& v) { return v.s_geom; }, o.tau_geom, d_geom);
  both("semantic (near class boundaries)", [](const MeshVertex& v) { return v.s_sem; }, o.tau_sem, d_sem);
  if (edges_out) *edges_out = edges;
  return rows;
}

nlohmann::json toJson(const std::vector<FlagLocation>& rows, const FeatureEdges& edges, const UncertaintyEvalOptions& o) {
  nlohmann::json j = {{"radius_m", o.radius}, {"creases", edges.creases}, {"open_edges", edges.open_edges}, {"class_edges", edges.class_edges}};
  for (const FlagLocation& r : rows)
    j["rows"].push_back({{"evidence", r.name}, {"selection", r.selection}, {"vertices", r.selected}, {"share_near", r.share_selected_near},
                         {"share_all_near", r.share_all_near}, {"lift", r.lift}});
  return j;
}

std::string toMarkdown(const std::vector<FlagLocation>& rows) {
  std::ostringstream o;
  o << "| evidence | vertices | selected | near a feature | all vertices near | lift |\n|---|---|---|---|---|---|\n";
  char line[256];
  for (const FlagLocation& r : rows) {
    std::snprintf(line, sizeof line, "| %s | %s | %zu | %.1f %% | %.1f %% | %.2fx |\n", r.name.c_str(), r.selection.c_str(), r.selected,
                  100 * r.share_selected_near, 100 * r.share_all_near, r.lift);
    o << line;
  }
  return o.str();
}

}  // namespace semesh::eval
