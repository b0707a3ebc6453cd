#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "commands.hpp"
#include "semesh/bench/bench_support.hpp"

namespace semesh::cli {

namespace {

std::string rangeText(double lo, double hi) {
  std::ostringstream s;
  s << "[" << lo << ", " << hi << "]";
  return s.str();
}

/// Empty when `text` is a finite number in [lo, hi], else what is wrong with it.
std::string checkNumber(const std::string& text, double lo, double hi, bool whole = false) {
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  const char* what = whole ? "a whole number" : "a number";
  if (text.empty() || end == nullptr || *end != '\0' || (whole && std::isfinite(x) && x != std::floor(x)))
    return "'" + text + "' is not " + what + " (expected one in " + rangeText(lo, hi) + ")";
  if (!std::isfinite(x) || x < lo || x > hi) return "'" + text + "' is outside " + rangeText(lo, hi);
  return {};
}

}  // namespace

CLI::Validator finiteIn(double lo, double hi) {
  return CLI::Validator([lo, hi](std::string& text) { return checkNumber(text, lo, hi); }, "NUMBER in " + rangeText(lo, hi));
}

CLI::Validator wholeIn(double lo, double hi) {
  return CLI::Validator([lo, hi](std::string& text) { return checkNumber(text, lo, hi, true); }, "INTEGER in " + rangeText(lo, hi));
}

CLI::Validator finiteListIn(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) {
        for (const std::string& item : splitList(text)) {
          const std::string problem = checkNumber(item, lo, hi);
          if (!problem.empty()) return problem;
        }
        return std::string();
      },
      "LIST of numbers in " + rangeText(lo, hi));
}

std::string readWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

CLI::Option* addSetOption(CLI::App& cmd, std::vector<std::string>& into, const std::string& help) {
  return cmd.add_option("--set", into, help)->allow_extra_args(false)->type_name("KEY=VALUE");
}

}  // namespace semesh::cli
