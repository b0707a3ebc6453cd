#pragma once
// PNG charts for `semesh ablate`, drawn with OpenCV (already a dependency): a metric
// against the threshold per variant, and one value per variant as dots.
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

/// The value axis of a per-variant chart: the values' range with a margin, which need not
/// start at zero (F1 of 92.60 against 92.65), hence dots, whose position is the value, and
/// not bars, whose length would read as it.
struct ValueAxis {
  double lo = 0, hi = 1;
};
ValueAxis valueAxis(const std::vector<double>& values);

/// One dot per (label, value) on valueAxis(values); the chart states the axis range.
/// Returns the axis used.
ValueAxis plotDots(const std::string& path, const std::string& title, const std::string& y_label, const std::vector<std::string>& labels,
                   const std::vector<double>& values);

}  // namespace semesh::cli
