#include "semesh/sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "semesh/errors.hpp"

namespace semesh::sim {

using V3 = Eigen::Vector3f;

void Scene::addTriangle(const V3& a, const V3& b, const V3& c, std::uint16_t k, std::uint32_t inst) {
  const int base = static_cast<int>(vertices.size());
  vertices.push_back(a);
  vertices.push_back(b);
  vertices.push_back(c);
  triangles.emplace_back(base, base + 1, base + 2);
  tri_class.push_back(k);
  tri_instance.push_back(inst);
}

void Scene::addQuad(const V3& a, const V3& b, const V3& c, const V3& d, std::uint16_t k, std::uint32_t inst) {
  addTriangle(a, b, c, k, inst);
  addTriangle(a, c, d, k, inst);
}

void Scene::addBox(const V3& lo, const V3& hi, std::uint16_t k, std::uint32_t inst, bool bottom) {
  const V3 p[8] = {{lo.x(), lo.y(), lo.z()}, {hi.x(), lo.y(), lo.z()}, {hi.x(), hi.y(), lo.z()}, {lo.x(), hi.y(), lo.z()},
                   {lo.x(), lo.y(), hi.z()}, {hi.x(), lo.y(), hi.z()}, {hi.x(), hi.y(), hi.z()}, {lo.x(), hi.y(), hi.z()}};
  addQuad(p[4], p[5], p[6], p[7], k, inst);  // top
  if (bottom) addQuad(p[0], p[3], p[2], p[1], k, inst);
  addQuad(p[0], p[1], p[5], p[4], k, inst);  // -y
  addQuad(p[1], p[2], p[6], p[5], k, inst);  // +x
  addQuad(p[2], p[3], p[7], p[6], k, inst);  // +y
  addQuad(p[3], p[0], p[4], p[7], k, inst);  // -x
}

void Scene::addCylinder(const V3& a, const V3& b, float r, int sides, std::uint16_t k, std::uint32_t inst) {
  const V3 axis = (b - a).normalized();
  V3 u = axis.unitOrthogonal();
  const V3 v = axis.cross(u);
  for (int i = 0; i < sides; ++i) {
    const float t0 = 2.0f * static_cast<float>(M_PI) * i / sides, t1 = 2.0f * static_cast<float>(M_PI) * (i + 1) / sides;
    const V3 d0 = r * (std::cos(t0) * u + std::sin(t0) * v), d1 = r * (std::cos(t1) * u + std::sin(t1) * v);
    addQuad(a + d0, a + d1, b + d1, b + d0, k, inst);
    addTriangle(b, b + d0, b + d1, k, inst);
    addTriangle(a, a + d1, a + d0, k, inst);
  }
}

double Scene::surfaceArea() const {
  double area = 0;
  for (const auto& t : triangles)
    area += 0.5 * (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).norm();
  return area;
}

namespace {

struct Opening {
  float u0, u1, v0, v1;  // along the wall, and height
  std::uint16_t cls;
};

/// A wall in the plane through `origin` spanned by `along` (unit, horizontal) and z, of
/// length `len` and height `h`, facing `inward`, with rectangular openings. Openings get
/// reveals (the wall's thickness) and a recessed panel of their own class.
void addWall(Scene& s, const V3& origin, const V3& along, const V3& inward, float len, float h, float thickness,
             const std::vector<Opening>& openings, std::uint32_t wall_inst) {
  // Split the wall into a grid by the openings' edges and keep cells outside every opening.
  std::vector<float> us{0.0f, len}, vs{0.0f, h};
  for (const auto& o : openings) {
    us.push_back(o.u0);
    us.push_back(o.u1);
    vs.push_back(o.v0);
    vs.push_back(o.v1);
  }
  std::sort(us.begin(), us.end());
  std::sort(vs.begin(), vs.end());
  const V3 up(0, 0, 1);
  auto at = [&](float u, float v) -> V3 { return origin + along * u + up * v; };
  // Counter-clockwise seen from inside: along x up points away from inward iff ... pick order by normal.
  const bool flip = along.cross(up).dot(inward) < 0;
  for (std::size_t i = 0; i + 1 < us.size(); ++i)
    for (std::size_t j = 0; j + 1 < vs.size(); ++j) {
      const float uc = 0.5f * (us[i] + us[i + 1]), vc = 0.5f * (vs[j] + vs[j + 1]);
      if (us[i + 1] - us[i] < 1e-4f || vs[j + 1] - vs[j] < 1e-4f) continue;
      bool inside = false;
      for (const auto& o : openings) inside = inside || (uc > o.u0 && uc < o.u1 && vc > o.v0 && vc < o.v1);
      if (inside) continue;
      V3 a = at(us[i], vs[j]), b = at(us[i + 1], vs[j]), c = at(us[i + 1], vs[j + 1]), d = at(us[i], vs[j + 1]);
      if (flip) s.addQuad(a, b, c, d, cls::kWall, wall_inst);
      else s.addQuad(a, d, c, b, cls::kWall, wall_inst);
    }
  const V3 out = -inward * thickness;
  for (const auto& o : openings) {
    const std::uint32_t inst = s.newInstance();
    const V3 a = at(o.u0, o.v0), b = at(o.u1, o.v0), c = at(o.u1, o.v1), d = at(o.u0, o.v1);
    // Reveals: wall-class faces from the wall plane to the recessed panel.
    s.addQuad(a, a + out, d + out, d, cls::kWall, wall_inst);
    s.addQuad(b, c, c + out, b + out, cls::kWall, wall_inst);
    s.addQuad(d, d + out, c + out, c, cls::kWall, wall_inst);
    if (o.v0 > 0.01f) s.addQuad(a, b, b + out, a + out, cls::kWall, wall_inst);
    // The panel (door leaf / glazing) facing inward.
    if (flip) s.addQuad(a + out, b + out, c + out, d + out, o.cls, inst);
    else s.addQuad(a + out, d + out, c + out, b + out, o.cls, inst);
  }
}

/// A straight railing: posts every `spacing` metres and a round handrail on top.
void addRailing(Scene& s, const V3& from, const V3& to, float height, float post, float spacing) {
  const std::uint32_t inst = s.newInstance();
  const V3 d = to - from;
  const int n = std::max(1, static_cast<int>(std::round(d.norm() / spacing)));
  for (int i = 0; i <= n; ++i) {
    const V3 p = from + d * (static_cast<float>(i) / n);
    s.addBox(p - V3(post / 2, post / 2, 0), p + V3(post / 2, post / 2, height), cls::kRailing, inst, false);
  }
  s.addCylinder(from + V3(0, 0, height + 0.025f), to + V3(0, 0, height + 0.025f), 0.025f, 8, cls::kRailing, inst);
  s.addCylinder(from + V3(0, 0, height * 0.5f), to + V3(0, 0, height * 0.5f), 0.015f, 6, cls::kRailing, inst);
}

Scene buildHall(std::uint64_t seed) {
  std::mt19937_64 rng(seed * 7919 + 13);
  auto uni = [&](double a, double b) { return static_cast<float>(std::uniform_real_distribution<double>(a, b)(rng)); };
  Scene s;
  const float L = uni(24, 34), W = uni(13, 17), Hw = uni(7, 9.5), T = 0.4f;
  s.length = L;
  s.width = W;
  s.wall_height = Hw;
  const int bays = static_cast<int>(std::floor((L - 6) / uni(3.6, 4.6)));
  const float bay = (L - 6) / bays, x0 = 3.0f;
  const float aisle = uni(3.0, 3.8);  // columns stand this far from the long walls
  const float col_r = uni(0.28, 0.42), col_h = uni(4.2, 5.2);

  // Floor and the barrel vault over the whole width (springing at the wall top).
  const std::uint32_t floor_inst = s.newInstance();
  const int nfx = static_cast<int>(std::ceil(L / 2)), nfy = static_cast<int>(std::ceil(W / 2));
  for (int i = 0; i < nfx; ++i)
    for (int j = 0; j < nfy; ++j) {
      const float xa = L * i / nfx, xb = L * (i + 1) / nfx, ya = W * j / nfy, yb = W * (j + 1) / nfy;
      s.addQuad(V3(xa, ya, 0), V3(xb, ya, 0), V3(xb, yb, 0), V3(xa, yb, 0), cls::kFloor, floor_inst);
    }
  const std::uint32_t vault_inst = s.newInstance();
  const int segs = 24;
  const float rv = W / 2;
  for (int k = 0; k < segs; ++k) {
    const float a0 = static_cast<float>(M_PI) * k / segs, a1 = static_cast<float>(M_PI) * (k + 1) / segs;
    const float y0 = W / 2 - rv * std::cos(a0), z0 = Hw + 0.6f * rv * std::sin(a0);
    const float y1 = W / 2 - rv * std::cos(a1), z1 = Hw + 0.6f * rv * std::sin(a1);
    for (int i = 0; i < nfx; ++i) {
      const float xa = L * i / nfx, xb = L * (i + 1) / nfx;
      s.addQuad(V3(xa, y0, z0), V3(xa, y1, z1), V3(xb, y1, z1), V3(xb, y0, z0), cls::kCeiling, vault_inst);
    }
  }
  // End walls close the vault's lunettes.
  for (int side = 0; side < 2; ++side) {
    const float x = side ? L : 0;
    const std::uint32_t inst = s.newInstance();
    for (int k = 0; k < segs; ++k) {
      const float a0 = static_cast<float>(M_PI) * k / segs, a1 = static_cast<float>(M_PI) * (k + 1) / segs;
      const V3 p0(x, W / 2 - rv * std::cos(a0), Hw + 0.6f * rv * std::sin(a0));
      const V3 p1(x, W / 2 - rv * std::cos(a1), Hw + 0.6f * rv * std::sin(a1));
      const V3 c(x, W / 2, Hw);
      if (side) s.addTriangle(c, p0, p1, cls::kWall, inst);
      else s.addTriangle(c, p1, p0, cls::kWall, inst);
    }
  }

  // Walls with doors and windows.
  std::vector<Opening> south, north, west, east;
  for (int b = 0; b < bays; ++b) {
    const float xc = x0 + bay * (b + 0.5f);
    if (b % 2 == 0) south.push_back({xc - 0.7f, xc + 0.7f, 2.6f, 5.2f, cls::kWindow});
    if (b % 2 == 1 || seed % 2) north.push_back({xc - 0.6f, xc + 0.6f, 5.6f, 6.8f, cls::kWindow});
  }
  south.push_back({1.0f, 2.2f, 0.0f, 2.4f, cls::kDoor});
  west.push_back({W / 2 - 1.1f, W / 2 + 1.1f, 0.0f, 3.4f, cls::kDoor});
  east.push_back({W / 2 - 0.9f, W / 2 + 0.9f, 3.0f, 5.5f, cls::kWindow});
  addWall(s, V3(0, 0, 0), V3(1, 0, 0), V3(0, 1, 0), L, Hw, T, south, s.newInstance());
  addWall(s, V3(0, W, 0), V3(1, 0, 0), V3(0, -1, 0), L, Hw, T, north, s.newInstance());
  addWall(s, V3(0, 0, 0), V3(0, 1, 0), V3(1, 0, 0), W, Hw, T, west, s.newInstance());
  addWall(s, V3(L, 0, 0), V3(0, 1, 0), V3(-1, 0, 0), W, Hw, T, east, s.newInstance());

  // Two colonnades with arcades above them: columns on plinths, semicircular arches.
  const float arcade_top = col_h + bay / 2 + 0.6f;
  for (int row = 0; row < 2; ++row) {
    const float y = row ? W - aisle : aisle;
    for (int b = 0; b <= bays; ++b) {
      const float x = x0 + bay * b;
      const std::uint32_t inst = s.newInstance();
      s.addBox(V3(x - col_r - 0.12f, y - col_r - 0.12f, 0), V3(x + col_r + 0.12f, y + col_r + 0.12f, 0.35f), cls::kColumn, inst, false);
      s.addCylinder(V3(x, y, 0.35f), V3(x, y, col_h), col_r, 20, cls::kColumn, inst);
      s.addBox(V3(x - col_r - 0.1f, y - col_r - 0.1f, col_h), V3(x + col_r + 0.1f, y + col_r + 0.1f, col_h + 0.25f), cls::kColumn, inst, true);
    }
    // Arcade wall from the column capitals to arcade_top, pierced by arches.
    const std::uint32_t arc_inst = s.newInstance();
    const float half = 0.25f;  // half thickness of the arcade wall
    for (int b = 0; b < bays; ++b) {
      const float xa = x0 + bay * b, xb = xa + bay, xc = 0.5f * (xa + xb), r = 0.5f * bay - col_r;
      const float zs = col_h + 0.25f;
      const int n = 12;
      for (int k = 0; k < n; ++k) {
        const float a0 = static_cast<float>(M_PI) * k / n, a1 = static_cast<float>(M_PI) * (k + 1) / n;
        const float xi0 = xc - r * std::cos(a0), zi0 = zs + r * std::sin(a0);
        const float xi1 = xc - r * std::cos(a1), zi1 = zs + r * std::sin(a1);
        // Spandrel: between the arch curve and arcade_top, on both faces.
        for (int f = 0; f < 2; ++f) {
          const float yf = y + (f ? half : -half);
          const V3 p0(xi0, yf, zi0), p1(xi1, yf, zi1), q0(xi0, yf, arcade_top), q1(xi1, yf, arcade_top);
          if (f) s.addQuad(p0, p1, q1, q0, cls::kWall, arc_inst);
          else s.addQuad(p0, q0, q1, p1, cls::kWall, arc_inst);
        }
        // Intrados (soffit of the arch).
        s.addQuad(V3(xi0, y - half, zi0), V3(xi1, y - half, zi1), V3(xi1, y + half, zi1), V3(xi0, y + half, zi0), cls::kWall, arc_inst);
      }
      // Piers above each capital up to where the arch starts.
      for (int f = 0; f < 2; ++f) {
        const float yf = y + (f ? half : -half);
        for (float xp : {xa, xb}) {
          const float w = col_r;
          const V3 a(xp - w, yf, zs), b2(xp + w, yf, zs), c(xp + w, yf, arcade_top), d(xp - w, yf, arcade_top);
          if (f) s.addQuad(a, b2, c, d, cls::kWall, arc_inst);
          else s.addQuad(a, d, c, b2, cls::kWall, arc_inst);
        }
      }
    }
    s.addBox(V3(x0 - col_r, y - half, arcade_top), V3(x0 + bays * bay + col_r, y + half, arcade_top + 0.3f), cls::kWall, arc_inst, true);
  }

  // A gallery along the north aisle at mid height, its edge guarded by a thin railing,
  // reached by a flight of stairs with its own railing.
  const float gz = uni(3.0, 3.6), gy0 = W - aisle + 0.6f, slab = 0.25f;
  const float gx0 = x0 + bay, gx1 = x0 + bay * (bays - 1);
  s.addBox(V3(gx0, gy0, gz - slab), V3(gx1, W, gz), cls::kFloor, s.newInstance(), true);
  addRailing(s, V3(gx0, gy0 + 0.05f, gz), V3(gx1, gy0 + 0.05f, gz), 1.0f, uni(0.03, 0.05), 1.0f);
  const float rise = 0.18f, run = 0.30f, sw = 1.2f;
  const int steps = static_cast<int>(std::ceil(gz / rise));
  const float sx_end = gx0, sx0 = sx_end - steps * run;
  const std::uint32_t stairs_inst = s.newInstance();
  for (int i = 0; i < steps; ++i) {
    const float xa = sx0 + i * run;
    s.addBox(V3(xa, W - sw, 0), V3(xa + run, W, std::min(gz, (i + 1) * rise)), cls::kStairs, stairs_inst, false);
  }
  addRailing(s, V3(sx0, W - sw + 0.05f, rise + 0.0f), V3(sx_end, W - sw + 0.05f, gz), 0.9f, 0.04f, 0.8f);

  // Benches in the nave, leaving a central walkway.
  const float walk_half = 1.3f;
  const int rows = 2 + static_cast<int>(seed % 3);
  for (int r = 0; r < rows; ++r) {
    const float x = x0 + bay * (1.5f + r * 1.2f);
    if (x > L - 5) break;
    for (int side = 0; side < 2; ++side) {
      const float ya = side ? W / 2 + walk_half + 0.2f : aisle + 0.9f;
      const float yb = side ? W - aisle - 0.9f : W / 2 - walk_half - 0.2f;
      if (yb - ya < 0.8f) continue;
      const std::uint32_t inst = s.newInstance();
      s.addBox(V3(x, ya, 0.40f), V3(x + 0.45f, yb, 0.47f), cls::kBench, inst, true);
      s.addBox(V3(x + 0.38f, ya, 0.47f), V3(x + 0.45f, yb, 0.95f), cls::kBench, inst, true);
      for (float yl : {ya + 0.05f, yb - 0.10f})
        s.addBox(V3(x + 0.05f, yl, 0), V3(x + 0.40f, yl + 0.05f, 0.40f), cls::kBench, inst, false);
    }
  }
  // Walking area: the nave's central walkway and the cross passages at both ends.
  s.walk_min = Eigen::Vector2d(2.2, W / 2 - walk_half + 0.3);
  s.walk_max = Eigen::Vector2d(L - 2.2, W / 2 + walk_half - 0.3);
  s.description = "hall " + std::to_string(L).substr(0, 4) + " x " + std::to_string(W).substr(0, 4) + " m, " +
                  std::to_string(bays) + " bays";
  return s;
}

}  // namespace

Scene buildScene(const SceneOptions& options) {
  if (options.kind == "hall") return buildHall(options.seed);
  throw Error("unknown scene '" + options.kind + "' (known: hall)");
}

}  // namespace semesh::sim
