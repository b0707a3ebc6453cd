#pragma once
// Numbers as text for the text exporters: printf's "%.{precision}g", byte for byte, at a
// fraction of its cost. A USD layer of a hall holds millions of numbers, and
// std::to_chars with a precision (like printf) spends most of the export formatting them.
#include <string>

namespace semesh {

/// Appends printf's `%.{precision}g` of `v` to `out` (the same text as std::to_chars with
/// chars_format::general and that precision; a precision below 1 counts as 1).
void appendGeneral(std::string& out, double v, int precision);

}  // namespace semesh
