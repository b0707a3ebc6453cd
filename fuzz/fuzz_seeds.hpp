#pragma once
// The seed corpus of every fuzz target, made from a tiny simulated recording and the
// shipped configurations: valid inputs that libFuzzer mutates, and that the regression
// test runs on every test run.
#include <string>

namespace semesh::fuzz {

/// Writes DIR/<target>/<seed> for every target; `source_dir` is the checkout (configs/).
/// Returns the number of seeds written.
std::size_t writeSeedCorpus(const std::string& dir, const std::string& source_dir);

}  // namespace semesh::fuzz
