#include "semesh/class_table.hpp"

#include <algorithm>
#include <cmath>

#include "semesh/errors.hpp"
#include "semesh/params.hpp"
#include "yaml_file.hpp"

namespace semesh {

namespace {

// SceneParsing-150 order (0-based), as OneFormer / Mask2Former ADE20K models output it.
const char* const kAde20kNames[150] = {
    "wall", "building", "sky", "floor", "tree", "ceiling", "road", "bed", "windowpane", "grass",
    "cabinet", "sidewalk", "person", "earth", "door", "table", "mountain", "plant", "curtain", "chair",
    "car", "water", "painting", "sofa", "shelf", "house", "sea", "mirror", "rug", "field",
    "armchair", "seat", "fence", "desk", "rock", "wardrobe", "lamp", "bathtub", "railing", "cushion",
    "base", "box", "column", "signboard", "chest of drawers", "counter", "sand", "sink", "skyscraper", "fireplace",
    "refrigerator", "grandstand", "path", "stairs", "runway", "case", "pool table", "pillow", "screen door", "stairway",
    "river", "bridge", "bookcase", "blind", "coffee table", "toilet", "flower", "book", "hill", "bench",
    "countertop", "stove", "palm", "kitchen island", "computer", "swivel chair", "boat", "bar", "arcade machine", "hovel",
    "bus", "towel", "light", "truck", "tower", "chandelier", "awning", "streetlight", "booth", "television receiver",
    "airplane", "dirt track", "apparel", "pole", "land", "bannister", "escalator", "ottoman", "bottle", "buffet",
    "poster", "stage", "van", "ship", "fountain", "conveyer belt", "canopy", "washer", "plaything", "swimming pool",
    "stool", "barrel", "basket", "waterfall", "tent", "bag", "minibike", "cradle", "oven", "ball",
    "food", "step", "tank", "trade name", "microwave", "pot", "animal", "bicycle", "lake", "dishwasher",
    "screen", "blanket", "sculpture", "hood", "sconce", "vase", "traffic light", "tray", "ashcan", "fan",
    "pier", "crt screen", "plate", "monitor", "bulletin board", "shower", "radiator", "glass", "clock", "flag"};

// Amorphous "stuff" classes; everything else is a countable "thing".
const char* const kStuff[] = {"wall", "building", "sky", "floor", "tree", "ceiling", "road", "grass", "sidewalk",
                              "earth", "mountain", "water", "sea", "field", "rock", "sand", "skyscraper", "path",
                              "stairs", "runway", "river", "bridge", "hill", "land", "dirt track", "stairway",
                              "lake", "waterfall", "swimming pool", "stage", "grandstand", "house", "tower"};

bool isStuff(const std::string& n) {
  for (const char* s : kStuff)
    if (n == s) return true;
  return false;
}

}  // namespace

std::array<std::uint8_t, 3> distinctColour(std::uint32_t id) {
  // Golden-ratio hue steps with alternating value: neighbouring ids look different.
  const double h = std::fmod(0.12 + id * 0.6180339887498949, 1.0) * 6.0;
  const double s = 0.65, v = (id % 2) ? 0.95 : 0.75;
  const int i = static_cast<int>(h);
  const double f = h - i, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = v, g = t, b = p;
  switch (i % 6) {
    case 0: r = v; g = t; b = p; break;
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    default: r = v; g = p; b = q; break;
  }
  return {{static_cast<std::uint8_t>(r * 255), static_cast<std::uint8_t>(g * 255), static_cast<std::uint8_t>(b * 255)}};
}

ClassTable ClassTable::ade20k() {
  ClassTable t;
  for (std::uint16_t i = 0; i < 150; ++i) {
    ClassInfo c;
    c.id = i;
    c.name = kAde20kNames[i];
    c.rgb = distinctColour(i);
    c.is_thing = !isStuff(c.name);
    t.classes_[i] = c;
  }
  // Tight truncation where surfaces lie close together (thin parts, furniture, steps);
  // mu0 elsewhere. The paper widens walls and floors (x 1.2) for noise averaging; with a
  // LiDAR's centimetre noise that only blurs corners, measured in docs/label_aware_tsdf.md
  // (configs/classes/paper_multipliers.yaml restores the paper's values).
  auto mult = [&](const char* name, double m) { t.classes_[*t.idOf(name)].truncation_multiplier = m; };
  for (const char* thin : {"railing", "bannister", "column", "stairs", "stairway", "step", "bench"}) mult(thin, 0.5);
  // Floors and ceilings have nothing thin behind them within a band: the behind-surface
  // drop-off (eq. 4a) only skews their zero crossing there (grazing rays weigh less behind
  // the surface than in front), so they fuse without it.
  for (const char* plane : {"floor", "ceiling"}) t.classes_[*t.idOf(plane)].drop_off = false;
  // A few centimetres across: at a few metres a mask of one is a few pixels wide, less than
  // the model's boundary error (docs/thin_structures.md).
  for (const char* thin : {"railing", "bannister", "pole"}) t.classes_[*t.idOf(thin)].thin = true;
  // Detail below a 10 cm voxel: posts, balusters, column mouldings, bench slats. Where the
  // map labels them, the integrator meshes them at half the voxel edge.
  for (const char* fine : {"railing", "bannister", "pole", "column", "bench"}) t.classes_[*t.idOf(fine)].fine_resolution = true;
  // Surfaces seen from one side only: a mask's "ceiling" on a point below the sensor, or
  // "road" above it, is a wrong-class segment (docs/instances.md). Not the floor: a gallery's
  // or a landing's slab is floor on its underside too, and that is seen from below.
  for (const char* up : {"road", "grass", "sidewalk", "earth", "field", "sand", "rug", "path", "runway", "dirt track", "land"})
    t.classes_[*t.idOf(up)].facing = Facing::Up;
  t.classes_[*t.idOf("ceiling")].facing = Facing::Down;
  // A few colours people expect to recognise at a glance.
  t.classes_[0].rgb = {{150, 150, 150}};   // wall
  t.classes_[3].rgb = {{140, 100, 70}};    // floor
  t.classes_[5].rgb = {{200, 200, 230}};   // ceiling
  t.classes_[8].rgb = {{100, 170, 230}};   // windowpane: glass, not a second floor brown
  t.classes_[14].rgb = {{40, 160, 150}};   // door: not a second bench purple
  t.classes_[38].rgb = {{230, 30, 30}};    // railing
  t.classes_[42].rgb = {{240, 200, 60}};   // column
  t.closed_ = true;
  t.source_ = "ade20k";
  return t;
}

ClassTable ClassTable::load(const std::string& path) {
  const YAML::Node root = detail::loadYamlFile(path);
  auto fail = [&](const YAML::Node& n, const std::string& m) -> ConfigError { return ConfigError(locationOf(n, path), m); };
  if (!root.IsMap()) throw fail(root, "a class table is a mapping with 'classes' (and optionally 'base', 'closed')");
  ClassTable t;
  if (root["base"]) {
    const std::string base = root["base"].as<std::string>("");
    if (base != "ade20k") throw fail(root["base"], "'base': unknown table '" + base + "' (known: ade20k)");
    t = ade20k();
  }
  t.source_ = path;
  t.closed_ = root["closed"] ? root["closed"].as<bool>(true) : true;
  const YAML::Node list = root["classes"];
  if (list && !list.IsSequence()) throw fail(list, "'classes': expected a list of {id, name, ...}");
  if (list) {
    for (std::size_t i = 0; i < list.size(); ++i) {
      const YAML::Node c = list[i];
      const std::string key = "classes[" + std::to_string(i) + "]";
      if (!c.IsMap() || !c["id"]) throw fail(c, "'" + key + "': expected {id: N, name: ...}");
      ClassInfo info;
      long long id = -1;
      try {
        id = c["id"].as<long long>();
      } catch (const YAML::Exception&) {
      }
      if (id < 0 || id >= 65535) throw fail(c["id"], "'" + key + ".id': expected an integer in [0, 65534]");
      info.id = static_cast<std::uint16_t>(id);
      if (const ClassInfo* existing = t.find(info.id)) info = *existing;
      if (c["name"]) info.name = c["name"].as<std::string>();
      if (info.name.empty()) throw fail(c, "'" + key + "': a class needs a name");
      if (c["thing"]) info.is_thing = c["thing"].as<bool>();
      if (c["truncation"]) {
        info.truncation_multiplier = c["truncation"].as<double>();
        if (!(info.truncation_multiplier > 0)) throw fail(c["truncation"], "'" + key + ".truncation': must be positive");
      }
      if (const YAML::Node d = c["drop_off"]) {
        try {
          info.drop_off = d.as<bool>();
        } catch (const YAML::Exception&) {
          throw fail(d, "'" + key + ".drop_off': expected true or false");
        }
      }
      if (const YAML::Node th = c["thin"]) {
        try {
          info.thin = th.as<bool>();
        } catch (const YAML::Exception&) {
          throw fail(th, "'" + key + ".thin': expected true or false");
        }
      }
      if (const YAML::Node r = c["resolution"]) {
        const std::string resolution = r.as<std::string>("");
        if (resolution == "fine") info.fine_resolution = true;
        else if (resolution == "coarse") info.fine_resolution = false;
        else throw fail(r, "'" + key + ".resolution': expected fine or coarse (got '" + resolution + "')");
      }
      if (const YAML::Node f = c["faces"]) {
        const std::string faces = f.as<std::string>("");
        if (faces == "up") info.facing = Facing::Up;
        else if (faces == "down") info.facing = Facing::Down;
        else if (faces == "any") info.facing = Facing::Any;
        else throw fail(f, "'" + key + ".faces': expected up, down or any (got '" + faces + "')");
      }
      if (c["color"]) {
        const auto rgb = c["color"].as<std::vector<int>>();
        if (rgb.size() != 3) throw fail(c["color"], "'" + key + ".color': expected [r, g, b]");
        for (int k = 0; k < 3; ++k) info.rgb[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(std::clamp(rgb[static_cast<std::size_t>(k)], 0, 255));
      } else if (!t.find(info.id)) {
        info.rgb = distinctColour(info.id);
      }
      t.classes_[info.id] = info;
    }
  }
  if (t.classes_.empty()) throw fail(root, "the class table has no classes");
  return t;
}

ClassTable ClassTable::fromSpec(const std::string& spec) { return spec.empty() || spec == "ade20k" ? ade20k() : load(spec); }

const ClassInfo* ClassTable::find(std::uint16_t id) const {
  auto it = classes_.find(id);
  return it == classes_.end() ? nullptr : &it->second;
}

std::optional<std::uint16_t> ClassTable::idOf(const std::string& name) const {
  for (const auto& kv : classes_)
    if (kv.second.name == name) return kv.first;
  return std::nullopt;
}

std::string ClassTable::nameOf(std::uint16_t id) const {
  const ClassInfo* c = find(id);
  return c ? c->name : "unknown(" + std::to_string(id) + ")";
}

std::array<std::uint8_t, 3> ClassTable::colourOf(std::uint16_t id) const {
  const ClassInfo* c = find(id);
  return c ? c->rgb : std::array<std::uint8_t, 3>{{90, 90, 90}};
}

std::vector<ClassInfo> ClassTable::all() const {
  std::vector<ClassInfo> out;
  for (const auto& kv : classes_) out.push_back(kv.second);
  return out;
}

}  // namespace semesh
