#include "semesh/util/text_match.hpp"

#include <algorithm>
#include <cctype>

namespace semesh {

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::vector<std::string> closestMatches(const std::string& word, const std::vector<std::string>& candidates,
                                        std::size_t max_results) {
  std::vector<std::pair<std::size_t, std::string>> scored;
  for (const auto& c : candidates) {
    const std::size_t d = editDistance(word, c);
    const std::size_t longest = std::max(word.size(), c.size());
    const std::size_t limit = std::max<std::size_t>(2, longest / 3);
    const bool prefix = !word.empty() && c.rfind(word, 0) == 0;
    if (d <= limit || prefix) scored.emplace_back(prefix ? std::min(d, limit) : d, c);
  }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::string> out;
  for (const auto& s : scored) {
    if (out.size() >= max_results) break;
    if (std::find(out.begin(), out.end(), s.second) == out.end()) out.push_back(s.second);
  }
  return out;
}

std::string joinNames(const std::vector<std::string>& names, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) out += (i ? sep : "") + names[i];
  return out;
}

std::string didYouMean(const std::string& word, const std::vector<std::string>& candidates) {
  const auto close = closestMatches(word, candidates);
  if (close.empty()) return "";
  std::vector<std::string> quoted;
  for (const auto& c : close) quoted.push_back("'" + c + "'");
  return " (did you mean " + joinNames(quoted, " or ") + "?)";
}

}  // namespace semesh
