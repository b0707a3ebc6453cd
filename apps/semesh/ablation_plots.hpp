#pragma once
// PNG charts for `semesh ablate`, drawn with OpenCV (already a dependency): a metric
// against the threshold per variant, and a bar chart.
#include <string>
#include <vector>

namespace semesh::cli {

struct Series {
  std::string name;
  std::vector<double> y;  ///< one value per x
};

/// Lines of y against x, one per series, with axes, ticks and a legend.
void plotLines(const std::string& path, const std::string& title, const std::string& x_label, const std::string& y_label,
               const std::vector<double>& x, const std::vector<Series>& series);

/// One bar per (label, value).
void plotBars(const std::string& path, const std::string& title, const std::string& y_label, const std::vector<std::string>& labels,
              const std::vector<double>& values);

}  // namespace semesh::cli
