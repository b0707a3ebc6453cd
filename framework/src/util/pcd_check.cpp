#include "semesh/util/pcd_check.hpp"

#include <cstdint>
#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "semesh/errors.hpp"

namespace semesh {

namespace {

constexpr std::size_t kMaxHeader = 1 << 16;
constexpr std::uint64_t kMaxPoints = 1ull << 31;

/// A line split as PCL splits it: on tab, CR and space only, runs merged; a leading
/// delimiter gives an empty first token (which PCL takes for an unknown keyword).
std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> w;
  std::string cur;
  bool any = false;
  for (char c : line) {
    if (c == ' ' || c == '\t' || c == '\r') {
      if (!cur.empty() || w.empty()) w.push_back(cur);
      cur.clear();
      any = true;
    } else {
      cur += c;
    }
  }
  if (!cur.empty() || (!any && w.empty())) w.push_back(cur);
  while (w.size() > 1 && w.back().empty()) w.pop_back();
  return w;
}

bool toCount(const std::string& s, std::uint64_t& v) {
  if (s.empty() || s.size() > 12) return false;
  v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<std::uint64_t>(c - '0');
  }
  return true;
}

}  // namespace

std::uint64_t checkPcdBytes(const std::string& bytes, const std::string& name) {
  auto fail = [&](const std::string& m) { throw DataError(name, "is not a valid PCD file: " + m); };
  std::size_t at = 0;
  std::vector<std::string> fields, types;
  std::vector<std::uint64_t> sizes, counts;
  std::uint64_t width = 0, height = 1, points = 0;
  bool have_width = false, have_points = false, have_fields = false;
  std::string data;
  while (data.empty()) {
    if (at >= bytes.size() || at > kMaxHeader) fail("no DATA line in its header");
    std::size_t end = bytes.find('\n', at);
    if (end == std::string::npos) end = bytes.size();
    std::string line = bytes.substr(at, end - at);
    at = end + 1;
    // PCL skips only truly empty lines and comments starting in the first column; a line
    // of spaces or a lone CR ends its header early and it then reads garbage (segfault,
    // found by fuzzing), so such lines are refused here.
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> w = words(line);
    if (w.empty() || w[0].empty()) fail("a header line starts with white space or is blank but for a carriage return");
    const std::string& key = w[0];
    const std::vector<std::string> values(w.begin() + 1, w.end());
    auto numbers = [&](std::vector<std::uint64_t>& out) {
      out.clear();
      for (const std::string& v : values) {
        std::uint64_t x = 0;
        if (!toCount(v, x)) fail(key + " has '" + v + "', not a whole number");
        out.push_back(x);
      }
    };
    if (key == "VERSION" || key == "VIEWPOINT") {
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      fields = values;
      have_fields = true;
    } else if (key == "SIZE") {
      numbers(sizes);
    } else if (key == "TYPE") {
      types = values;
    } else if (key == "COUNT") {
      numbers(counts);
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::vector<std::uint64_t> v;
      numbers(v);
      if (v.size() != 1) fail(key + " needs one number");
      if (key == "WIDTH") width = v[0], have_width = true;
      else if (key == "HEIGHT") height = v[0];
      else points = v[0], have_points = true;
    } else if (key == "DATA") {
      if (values.size() != 1 || (values[0] != "ascii" && values[0] != "binary" && values[0] != "binary_compressed"))
        fail("DATA must be ascii, binary or binary_compressed");
      data = values[0];
    } else {
      fail("unknown header keyword '" + key.substr(0, 40) + "'");
    }
  }
  // PCL's header parser keeps reading header keywords on the lines after DATA (and then
  // takes them as the header), so a body that starts like one is refused.
  if (at > bytes.size()) at = bytes.size();  // DATA was the last line, without a newline
  {
    const std::size_t end = std::min(bytes.size(), bytes.find('\n', at));
    const std::vector<std::string> w = words(bytes.substr(at, end - at));
    static const char* kKeywords[] = {"VERSION", "FIELDS", "COLUMNS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
    if (!w.empty())
      for (const char* k : kKeywords)
        if (w[0].rfind(k, 0) == 0) fail("the body after DATA starts with the header keyword " + std::string(k));
  }
  if (!have_fields || fields.empty()) fail("no FIELDS");
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (sizes.size() != fields.size() || types.size() != fields.size() || counts.size() != fields.size())
    fail("FIELDS, SIZE, TYPE and COUNT list " + std::to_string(fields.size()) + ", " + std::to_string(sizes.size()) + ", " +
         std::to_string(types.size()) + " and " + std::to_string(counts.size()) + " entries");
  std::uint64_t point_bytes = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const std::uint64_t s = sizes[i];
    if (s != 1 && s != 2 && s != 4 && s != 8) fail("field '" + fields[i] + "' has SIZE " + std::to_string(s) + " (PCD has 1, 2, 4, 8)");
    if (types[i] != "I" && types[i] != "U" && types[i] != "F") fail("field '" + fields[i] + "' has TYPE '" + types[i] + "' (PCD has I, U, F)");
    if (types[i] == "F" && s != 4 && s != 8) fail("float field '" + fields[i] + "' of SIZE " + std::to_string(s));
    if (counts[i] == 0 || counts[i] > 1 << 20) fail("field '" + fields[i] + "' has COUNT " + std::to_string(counts[i]));
    point_bytes += s * counts[i];
  }
  if (!have_width) fail("no WIDTH");
  if (height == 0 || width > kMaxPoints || height > kMaxPoints || width * height > kMaxPoints) fail("impossible WIDTH x HEIGHT");
  if (!have_points) points = width * height;
  if (points != width * height)
    fail("POINTS " + std::to_string(points) + " is not WIDTH x HEIGHT = " + std::to_string(width * height));
  const std::uint64_t body = bytes.size() >= at ? bytes.size() - at : 0;
  if (data == "binary" && body < points * point_bytes)
    fail("the binary body holds " + std::to_string(body) + " bytes, " + std::to_string(points) + " points of " +
         std::to_string(point_bytes) + " bytes need " + std::to_string(points * point_bytes) + " (truncated?)");
  if (data == "binary_compressed") {
    if (body < 8) fail("the compressed body has no size words");
    std::uint32_t compressed = 0, uncompressed = 0;
    std::memcpy(&compressed, bytes.data() + at, 4);
    std::memcpy(&uncompressed, bytes.data() + at + 4, 4);
    if (compressed > body - 8) fail("the compressed body claims " + std::to_string(compressed) + " bytes, the file holds " + std::to_string(body - 8));
    if (uncompressed != points * point_bytes)
      fail("the compressed body unpacks to " + std::to_string(uncompressed) + " bytes, " + std::to_string(points) + " points need " +
           std::to_string(points * point_bytes));
    if (points > 0 && compressed == 0) fail("the compressed body is empty");
  }
  return points;
}

std::uint64_t checkPcdFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw DataError(path, "cannot be opened");
  std::ostringstream ss;
  ss << f.rdbuf();
  return checkPcdBytes(ss.str(), path);
}

}  // namespace semesh
