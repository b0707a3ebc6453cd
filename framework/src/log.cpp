#include "semesh/log.hpp"

#include <atomic>
#include <cstdio>
#include <mutex>

#include "host/progress.hpp"

namespace semesh {

namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::Info)};
std::mutex g_log_mutex;
}  // namespace

void setLogLevel(LogLevel level) { g_level = static_cast<int>(level); }
LogLevel logLevel() { return static_cast<LogLevel>(g_level.load()); }

void logMessage(LogLevel level, const std::string& message) {
  if (static_cast<int>(level) < g_level.load()) return;
  static const char* const prefix[] = {"debug: ", "", "warning: ", "error: "};
  std::lock_guard<std::mutex> lock(g_log_mutex);
  detail::ProgressLine::clearForLog();
  std::fprintf(stderr, "%s%s\n", prefix[static_cast<int>(level)], message.c_str());
  detail::ProgressLine::redrawAfterLog();
  std::fflush(stderr);
}

}  // namespace semesh
