#include "progress.hpp"

#include <cstdio>
#include <mutex>

#include "semesh/log.hpp"

namespace semesh::detail {

namespace {
std::mutex g_bar_mutex;
std::string g_bar_text;  // what is on the terminal now; empty when nothing is drawn
bool g_bar_active = false;

std::string clock(double s) {
  if (s < 0) s = 0;
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%ld:%02ld", t / 60, t % 60);
  return buf;
}
}  // namespace

ProgressLine::ProgressLine(bool terminal, double log_interval_s, std::optional<std::size_t> total_scans)
    : terminal_(terminal), log_interval_s_(log_interval_s), total_(total_scans),
      start_(std::chrono::steady_clock::now()), last_print_(start_) {}

ProgressLine::~ProgressLine() { done(); }

std::string ProgressLine::render(std::size_t scans, std::size_t points, double recording_s) const {
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double pts_per_s = wall > 0 ? points / wall : 0.0;
  char rate[64];
  std::snprintf(rate, sizeof(rate), "%.2f Mpts/s, %.1fx real time", pts_per_s * 1e-6, wall > 0 ? recording_s / wall : 0.0);
  std::string text;
  if (total_ && *total_ > 0) {
    const double frac = std::min(1.0, static_cast<double>(scans) / static_cast<double>(*total_));
    const int width = 24;
    const int filled = static_cast<int>(frac * width);
    text = "[" + std::string(static_cast<std::size_t>(filled), '#') + std::string(static_cast<std::size_t>(width - filled), '.') + "] ";
    text += std::to_string(scans) + "/" + std::to_string(*total_) + " scans, " + rate;
    if (frac > 0) text += ", ETA " + clock(wall * (1.0 - frac) / frac);
  } else {
    text = std::to_string(scans) + " scans, " + rate;
  }
  return text;
}

void ProgressLine::update(std::size_t scans, std::size_t points, double recording_s) {
  const auto now = std::chrono::steady_clock::now();
  if (terminal_) {
    // Redraw at most ~10 times a second: a terminal is slow.
    if (std::chrono::duration<double>(now - last_print_).count() < 0.1 && scans > 1) return;
    last_print_ = now;
    const std::string text = render(scans, points, recording_s);
    std::lock_guard<std::mutex> lock(g_bar_mutex);
    g_bar_text = text;
    g_bar_active = true;
    std::fprintf(stderr, "\r\033[K%s", text.c_str());
    std::fflush(stderr);
    return;
  }
  if (std::chrono::duration<double>(now - last_print_).count() < log_interval_s_) return;
  last_print_ = now;
  logInfo("progress: " + render(scans, points, recording_s));
}

void ProgressLine::done() {
  std::lock_guard<std::mutex> lock(g_bar_mutex);
  if (g_bar_active) std::fprintf(stderr, "\r\033[K");
  g_bar_active = false;
  g_bar_text.clear();
}

void ProgressLine::clearForLog() {
  std::lock_guard<std::mutex> lock(g_bar_mutex);
  if (g_bar_active) std::fprintf(stderr, "\r\033[K");
}

void ProgressLine::redrawAfterLog() {
  std::lock_guard<std::mutex> lock(g_bar_mutex);
  if (g_bar_active) std::fprintf(stderr, "%s", g_bar_text.c_str());
}

}  // namespace semesh::detail
