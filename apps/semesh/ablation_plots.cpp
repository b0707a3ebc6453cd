#include "ablation_plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "semesh/class_table.hpp"
#include "semesh/errors.hpp"

namespace semesh::cli {

namespace {

constexpr int kW = 900, kH = 560, kLeft = 80, kRight = 220, kTop = 50, kBottom = 70;

cv::Scalar colour(std::size_t i) {
  const auto c = distinctColour(static_cast<std::uint32_t>(i + 1));
  return cv::Scalar(c[2], c[1], c[0]);
}

std::string fmt(double v, int decimals = 2) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

/// Enough decimals for ticks `step` apart to read differently.
int decimalsFor(double step) { return step >= 5 ? 0 : step >= 0.5 ? 1 : step >= 0.05 ? 2 : 3; }

void frame(cv::Mat& img, const std::string& title, const std::string& x_label, const std::string& y_label, double y_lo, double y_hi) {
  cv::rectangle(img, {kLeft, kTop}, {kW - kRight, kH - kBottom}, cv::Scalar(0, 0, 0), 1);
  cv::putText(img, title, {kLeft, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
  cv::putText(img, x_label, {(kW - kRight) / 2, kH - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, y_label, {5, kTop - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  for (int k = 0; k <= 5; ++k) {
    const double v = y_lo + (y_hi - y_lo) * k / 5;
    const int y = kH - kBottom - (kH - kBottom - kTop) * k / 5;
    cv::line(img, {kLeft - 5, y}, {kW - kRight, y}, cv::Scalar(225, 225, 225), 1);
    cv::putText(img, fmt(v, decimalsFor((y_hi - y_lo) / 5)), {5, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
}

/// Series `s`'s marker: a circle, square, triangle or diamond, smaller for later series,
/// outlined, so that series with the same values (an ablation that changed nothing) still
/// show one inside the other.
void marker(cv::Mat& img, cv::Point at, std::size_t s) {
  const int r = std::max(3, 9 - 2 * static_cast<int>(s / 4));
  std::vector<cv::Point> shape;
  switch (s % 4) {
    case 0: cv::circle(img, at, r, colour(s), -1, cv::LINE_AA); cv::circle(img, at, r, cv::Scalar(0, 0, 0), 1, cv::LINE_AA); return;
    case 1: shape = {{at.x - r, at.y - r}, {at.x + r, at.y - r}, {at.x + r, at.y + r}, {at.x - r, at.y + r}}; break;
    case 2: shape = {{at.x, at.y - r}, {at.x + r, at.y + r}, {at.x - r, at.y + r}}; break;
    default: shape = {{at.x, at.y - r}, {at.x + r, at.y}, {at.x, at.y + r}, {at.x - r, at.y}}; break;
  }
  cv::fillConvexPoly(img, shape, colour(s), cv::LINE_AA);
  cv::polylines(img, shape, true, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

void save(const std::string& path, const cv::Mat& img) {
  if (!cv::imwrite(path, img)) throw DataError(path, "cannot write the PNG");
}

}  // namespace

void plotLines(const std::string& path, const std::string& title, const std::string& x_label, const std::string& y_label,
               const std::vector<double>& x, const std::vector<Series>& series) {
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  double lo = 1e300, hi = -1e300;
  for (const Series& s : series)
    for (double v : s.y) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (!(hi > lo)) {
    lo -= 1;
    hi += 1;
  }
  const double pad = 0.05 * (hi - lo);
  lo -= pad;
  hi += pad;
  frame(img, title, x_label, y_label, lo, hi);
  const double x0 = x.empty() ? 0 : x.front(), x1 = x.empty() ? 1 : x.back();
  auto px = [&](double v) { return kLeft + static_cast<int>((kW - kRight - kLeft) * (x1 > x0 ? (v - x0) / (x1 - x0) : 0.5)); };
  auto py = [&](double v) { return kH - kBottom - static_cast<int>((kH - kBottom - kTop) * (v - lo) / (hi - lo)); };
  for (double v : x) cv::putText(img, fmt(v), {px(v) - 12, kH - kBottom + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  for (std::size_t s = 0; s < series.size(); ++s) {
    for (std::size_t i = 0; i + 1 < series[s].y.size() && i + 1 < x.size(); ++i)
      cv::line(img, {px(x[i]), py(series[s].y[i])}, {px(x[i + 1]), py(series[s].y[i + 1])}, colour(s), 2, cv::LINE_AA);
    for (std::size_t i = 0; i < series[s].y.size() && i < x.size(); ++i) marker(img, {px(x[i]), py(series[s].y[i])}, s);
    const int ly = kTop + 20 + 22 * static_cast<int>(s);
    cv::line(img, {kW - kRight + 15, ly - 5}, {kW - kRight + 40, ly - 5}, colour(s), 2);
    marker(img, {kW - kRight + 27, ly - 5}, s);
    cv::putText(img, series[s].name, {kW - kRight + 45, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  save(path, img);
}

ValueAxis valueAxis(const std::vector<double>& values) {
  if (values.empty()) return {};
  const auto [mn, mx] = std::minmax_element(values.begin(), values.end());
  // The spread with a margin, and at least 1 % of the values' size: differences below that
  // (92.6301 against 92.6304) are noise, and an axis stretched to them would show them large.
  const double width = std::max(1.3 * (*mx - *mn), std::max(1e-6, 0.01 * std::abs(*mx)));
  const double mid = 0.5 * (*mn + *mx);
  return {mid - 0.5 * width, mid + 0.5 * width};
}

ValueAxis plotDots(const std::string& path, const std::string& title, const std::string& y_label, const std::vector<std::string>& labels,
                   const std::vector<double>& values) {
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  const ValueAxis axis = valueAxis(values);
  frame(img, title, "", y_label, axis.lo, axis.hi);
  const int digits = std::min(decimalsFor((axis.hi - axis.lo) / 5) + 1, 3);
  const std::string range = "axis " + fmt(axis.lo, digits) + " to " + fmt(axis.hi, digits) + (axis.lo > 0 ? ", not from zero" : "");
  cv::putText(img, range, {kLeft, kTop - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(90, 90, 90), 1, cv::LINE_AA);
  const int n = static_cast<int>(values.size()), step = n ? (kW - kRight - kLeft) / n : 0;
  for (int i = 0; i < n; ++i) {
    const double v = values[static_cast<std::size_t>(i)];
    const int x = kLeft + i * step + step / 2, y = kH - kBottom - static_cast<int>((kH - kBottom - kTop) * (v - axis.lo) / (axis.hi - axis.lo));
    const cv::Scalar c = colour(static_cast<std::size_t>(i));
    cv::line(img, {kLeft, y}, {kW - kRight, y}, cv::Scalar(235, 235, 235), 1);  // a level to compare the others with
    cv::circle(img, {x, y}, 7, c, -1, cv::LINE_AA);
    cv::putText(img, fmt(v, digits), {x - 22, y - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    const int ly = kTop + 20 + 22 * i;
    cv::circle(img, {kW - kRight + 25, ly - 5}, 6, c, -1, cv::LINE_AA);
    cv::putText(img, labels[static_cast<std::size_t>(i)], {kW - kRight + 42, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  save(path, img);
  return axis;
}

}  // namespace semesh::cli
