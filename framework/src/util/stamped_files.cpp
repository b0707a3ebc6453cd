#include "semesh/util/stamped_files.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <boost/filesystem.hpp>

namespace semesh {

namespace fs = boost::filesystem;

std::optional<Timestamp> StampedFiles::parseStamp(const std::string& stem) {
  if (stem.empty() || stem.size() > 40) return std::nullopt;
  const bool digits = stem.find_first_not_of("0123456789") == std::string::npos;
  if (digits) {
    if (stem.size() > 19) return std::nullopt;
    return static_cast<Timestamp>(std::strtoll(stem.c_str(), nullptr, 10));
  }
  if (std::count(stem.begin(), stem.end(), '.') != 1 || stem.find_first_not_of("0123456789.") != std::string::npos) return std::nullopt;
  const auto dot = stem.find('.');
  const std::string sec = stem.substr(0, dot), frac = (stem.substr(dot + 1) + "000000000").substr(0, 9);
  if (sec.empty() || sec.size() > 10) return std::nullopt;
  return static_cast<Timestamp>(std::strtoll(sec.c_str(), nullptr, 10)) * kNsPerSecond + std::strtoll(frac.c_str(), nullptr, 10);
}

StampedFiles::StampedFiles(const std::string& folder, const std::vector<std::string>& extensions) : folder_(folder) {
  boost::system::error_code ec;
  if (!fs::is_directory(folder, ec)) return;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& p = it->path();
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end()) continue;
    if (const auto t = parseStamp(p.stem().string())) files_[*t] = p.string();
  }
}

std::optional<std::string> StampedFiles::nearest(Timestamp t, Timestamp tolerance) const {
  if (files_.empty()) return std::nullopt;
  auto hi = files_.lower_bound(t);
  const std::string* best = nullptr;
  Timestamp best_d = tolerance + 1;
  if (hi != files_.end() && hi->first - t < best_d) {
    best_d = hi->first - t;
    best = &hi->second;
  }
  if (hi != files_.begin()) {
    auto lo = std::prev(hi);
    if (t - lo->first < best_d) {
      best_d = t - lo->first;
      best = &lo->second;
    }
  }
  if (!best || best_d > tolerance) return std::nullopt;
  return *best;
}

std::vector<std::string> cameraFolders(const std::string& root, const std::vector<std::string>& names) {
  std::vector<std::string> out;
  boost::system::error_code ec;
  for (const auto& n : names) {
    const fs::path sub = fs::path(root) / n;
    out.push_back(fs::is_directory(sub, ec) ? sub.string() : root);
  }
  return out;
}

}  // namespace semesh
