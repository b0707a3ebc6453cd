#pragma once
// A direct decoder for the PNGs a run reads most: masks and label images, 8 bits per
// channel, gray, RGB or RGBA, not interlaced. Their pixel data is mostly long runs of one
// colour, which zlib's inflate copies a byte at a time; libdeflate inflates the same
// stream many times faster, and the whole decoding of a 752 x 480 panoptic mask takes
// about a third of libpng's time (bench_io, docs/benchmarks.md). The chunks' CRCs and the
// stream's Adler-32 are still checked.
//
// Anything else (other depths, palettes, transparency chunks, interlacing, a conversion
// libpng does with arithmetic, or any damage at all) is declined, and the caller decodes
// with libpng, which then also words the error. So the pixels and the errors are libpng's
// whichever way an image goes.
#include <cstddef>
#include <cstdint>

#include <opencv2/core/mat.hpp>

#include "semesh/util/image_codec.hpp"

namespace semesh::detail {

/// Decodes `data` into `out` (the type decodeImage gives for `want`) and returns true, or
/// returns false, leaving `out` empty, for a PNG this path does not take.
bool decodePngDirect(const std::uint8_t* data, std::size_t size, ImageChannels want, cv::Mat& out);

}  // namespace semesh::detail
