#pragma once
// PNG and JPEG decoding for the stages a run loads (bag and folder sources, mask readers),
// through libpng and libjpeg-turbo directly. OpenCV's image codecs decode with the same two
// libraries, but Debian's build of them also links GDAL, GDCM, OpenEXR, HEIF and a hundred
// more libraries, whose loading cost every run about a tenth of a second before its first
// scan. The pixels are those cv::imdecode gives for the same flags (tests compare them).
// The kinds of PNG masks come in (8-bit gray, RGB, RGBA) are inflated by libdeflate instead
// of libpng's zlib, several times faster (src/util/png_direct.hpp).
#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core/mat.hpp>

#include "semesh/export.hpp"

namespace semesh {

/// What a decoded image holds; the matching OpenCV flags in brackets.
enum class ImageChannels {
  AsStored,  ///< gray, BGR or BGRA as the file holds it, 8 or 16 bits (IMREAD_UNCHANGED)
  Color,     ///< 8-bit BGR whatever the file holds (IMREAD_COLOR)
  Gray,      ///< one channel at the file's depth, 8 or 16 bits (IMREAD_GRAYSCALE | IMREAD_ANYDEPTH)
};

/// Decodes a PNG or a JPEG (told apart by their first bytes). A damaged, truncated or
/// unsupported image (not PNG or JPEG; a CMYK JPEG) throws DataError(what, reason).
/// Orientation tags are not applied: a camera frame is used as the sensor stored it.
SEMESH_API cv::Mat decodeImage(const std::uint8_t* data, std::size_t size, ImageChannels channels, const std::string& what);

/// decodeImage of a file's bytes; DataError(path, ...) when it cannot be read or decoded.
SEMESH_API cv::Mat readImageFile(const std::string& path, ImageChannels channels);

}  // namespace semesh
