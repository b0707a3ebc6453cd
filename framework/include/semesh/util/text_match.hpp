#pragma once
#include <string>
#include <vector>

namespace semesh {

/// Levenshtein edit distance, for "did you mean" suggestions.
std::size_t editDistance(const std::string& a, const std::string& b);

/// The candidates closest to `word` (at most `max_results`, only plausible ones: distance
/// no more than a third of the longer word, at least 2), best first.
std::vector<std::string> closestMatches(const std::string& word,
                                        const std::vector<std::string>& candidates,
                                        std::size_t max_results = 3);

/// " (did you mean 'a' or 'b'?)" or "" when nothing is close.
std::string didYouMean(const std::string& word, const std::vector<std::string>& candidates);

/// "a, b, c"
std::string joinNames(const std::vector<std::string>& names, const std::string& sep = ", ");

}  // namespace semesh
