#pragma once
// The semantic label space: class ids, names, colours, thing/stuff, and the per-class
// truncation multiplier the label-aware TSDF uses. Default: ADE20K's 150 classes with
// 0-based ids, the label space of OneFormer's / Mask2Former's ADE20K models.
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "semesh/export.hpp"

namespace semesh {

/// Which way a class's surfaces face in a level world frame. A floor's top can be seen only
/// from above it and a ceiling only from below, whatever a mask says.
enum class Facing : std::uint8_t { Any, Up, Down };

struct ClassInfo {
  std::uint16_t id = 0;
  std::string name;
  std::array<std::uint8_t, 3> rgb{{128, 128, 128}};
  bool is_thing = false;
  double truncation_multiplier = 1.0;  ///< f_label of the dynamic truncation
  bool drop_off = true;                ///< eq. 4a behind this class's surfaces (false: nothing thin lies behind them)
  /// Narrower than a mask's boundary error (railings, bannisters, poles): the mask filters
  /// keep its segments whole, and the map lets its label win on a share of the votes.
  bool thin = false;
  /// Finer than the map's voxel (railings, columns, benches): where the map's labels show
  /// this class on a surface, the integrator refines the blocks to half the voxel edge
  /// (`resolution: fine` in a table file; docs/thin_structures.md).
  bool fine_resolution = false;
  /// Up (floors, roads): a point of this class lies below the sensor that saw it; Down
  /// (ceilings): above it. The integrator drops a label that contradicts this.
  Facing facing = Facing::Any;
};

class SEMESH_API ClassTable {
 public:
  /// ADE20K-150 (ids 0..149) with semesh's colours, truncation multipliers and drop-off
  /// rules (docs/label_aware_tsdf.md says how they were chosen).
  static ClassTable ade20k();
  /// Reads a table file:
  ///   base: ade20k          # optional: start from the built-in table, then override
  ///   closed: true          # labels outside the table are errors (false: "unknown")
  ///   classes:
  ///     - {id: 38, name: railing, color: [255, 0, 0], thing: true, truncation: 0.5, drop_off: true, thin: true}
  ///     - {id: 5, name: ceiling, faces: down}   # up, down or any
  ///     - {id: 42, name: column, resolution: fine}  # fine or coarse
  static ClassTable load(const std::string& path);
  /// "ade20k" or a file path.
  static ClassTable fromSpec(const std::string& spec);

  const ClassInfo* find(std::uint16_t id) const;
  /// Id of the class with this name, if any.
  std::optional<std::uint16_t> idOf(const std::string& name) const;
  std::string nameOf(std::uint16_t id) const;  ///< "unknown(<id>)" outside the table
  std::array<std::uint8_t, 3> colourOf(std::uint16_t id) const;
  bool closed() const { return closed_; }
  std::size_t size() const { return classes_.size(); }
  std::vector<ClassInfo> all() const;
  void set(const ClassInfo& info) { classes_[info.id] = info; }
  std::string source() const { return source_; }

 private:
  std::map<std::uint16_t, ClassInfo> classes_;
  bool closed_ = false;
  std::string source_ = "ade20k";
};

/// A well-spread colour for any id (used for instances and tables without colours).
SEMESH_API std::array<std::uint8_t, 3> distinctColour(std::uint32_t id);

}  // namespace semesh
