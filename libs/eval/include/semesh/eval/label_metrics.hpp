#pragma once
// Label-transfer accuracy against per-point ground truth: precision (labelled points whose
// class is right), coverage (labelled points / points inside a camera's view), per class,
// and the confusion matrix.
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "semesh/class_table.hpp"

namespace semesh::eval {

struct LabelMetrics {
  std::size_t scans = 0, points = 0, in_view = 0, labelled = 0, correct = 0;
  /// confusion[gt][predicted] over labelled points.
  std::map<std::uint16_t, std::map<std::uint16_t, std::size_t>> confusion;
  std::map<std::uint16_t, std::size_t> in_view_by_class;
  double precision() const { return labelled ? static_cast<double>(correct) / labelled : 0.0; }
  double coverage() const { return in_view ? static_cast<double>(labelled) / in_view : 0.0; }
  nlohmann::json toJson(const ClassTable& classes) const;
  std::string toText(const ClassTable& classes) const;
};

/// Reads every `<scan_stamp_ns>.pcd` in `labelled_dir` (written by direct_projection with
/// write_labelled) and the simulator's `gt_labels/<scan_stamp_ns>.bin` in `gt_dir`; a point
/// is matched to its ground truth by ring and firing column (t_ns / column period).
/// `columns` and `rate_hz` describe the LiDAR (read from gt_dir/../recording.json if 0).
LabelMetrics evaluateLabels(const std::string& labelled_dir, const std::string& gt_dir, int columns = 0, double rate_hz = 0);

}  // namespace semesh::eval
