#pragma once
#include <string>

#include "semesh/export.hpp"

namespace semesh {

enum class LogLevel { Debug = 0, Info = 1, Warn = 2, Error = 3, Quiet = 4 };

/// Messages to stderr, one line each, prefixed by level; safe from several threads.
/// (The progress bar, when shown, is redrawn after a message.)
SEMESH_API void setLogLevel(LogLevel level);
SEMESH_API LogLevel logLevel();
SEMESH_API void logMessage(LogLevel level, const std::string& message);
inline void logInfo(const std::string& m) { logMessage(LogLevel::Info, m); }
inline void logWarn(const std::string& m) { logMessage(LogLevel::Warn, m); }
inline void logError(const std::string& m) { logMessage(LogLevel::Error, m); }
inline void logDebug(const std::string& m) { logMessage(LogLevel::Debug, m); }

}  // namespace semesh
