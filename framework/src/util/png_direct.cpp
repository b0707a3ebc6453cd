#include "png_direct.hpp"

#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include <libdeflate.h>

namespace semesh::detail {

namespace {

// libpng's default limits on a side; beyond them libpng refuses, so this path must too.
constexpr std::uint32_t kMaxSide = 1000000;
// Larger images are rare enough to leave to libpng rather than hold a buffer this big.
constexpr std::size_t kMaxFilteredBytes = std::size_t{1} << 30;
// The per-thread buffers are kept between images (masks come one after another at the
// same size), unless an image made them larger than this.
constexpr std::size_t kKeptBufferBytes = std::size_t{64} << 20;

std::uint32_t bigEndian32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}

bool isLetter(std::uint8_t c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
bool isType(const std::uint8_t* type, const char* name) { return std::memcmp(type, name, 4) == 0; }

struct Header {
  std::uint32_t width = 0, height = 0;
  int channels = 0;  ///< 1 gray, 3 RGB, 4 RGBA
  std::size_t rowBytes() const { return std::size_t{width} * static_cast<std::size_t>(channels); }
};

/// The header of a PNG this path takes, or false: 8 bits, gray / RGB / RGBA, the standard
/// compression and filter methods, no interlacing.
bool readHeader(const std::uint8_t* payload, std::uint32_t length, Header& h) {
  if (length != 13) return false;
  h.width = bigEndian32(payload);
  h.height = bigEndian32(payload + 4);
  const int depth = payload[8], colour = payload[9];
  if (h.width == 0 || h.height == 0 || h.width > kMaxSide || h.height > kMaxSide) return false;
  if (depth != 8 || payload[10] != 0 || payload[11] != 0 || payload[12] != 0) return false;
  h.channels = colour == 0 ? 1 : colour == 2 ? 3 : colour == 6 ? 4 : 0;
  return h.channels != 0 && h.height * (h.rowBytes() + 1) <= kMaxFilteredBytes;
}

/// Conversions done here without arithmetic; colour to gray (libpng's weighted sum) is not.
bool takes(const Header& h, ImageChannels want) { return !(want == ImageChannels::Gray && h.channels != 1); }

/// Walks the chunks from the signature to IEND, checking every CRC, and gathers the image
/// data. False for anything this path leaves to libpng (see the header comment).
bool gatherImageData(const std::uint8_t* data, std::size_t size, ImageChannels want, Header& header, std::vector<std::uint8_t>& stream) {
  static const std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (size < 8 || std::memcmp(data, kSignature, 8) != 0) return false;
  stream.clear();
  std::size_t pos = 8;
  bool have_header = false, in_data = false, data_done = false;
  while (true) {
    if (size - pos < 12) return false;  // truncated
    const std::uint32_t length = bigEndian32(data + pos);
    if (length > 0x7FFFFFFFu || size - pos - 12 < length) return false;
    const std::uint8_t* type = data + pos + 4;
    const std::uint8_t* payload = type + 4;
    if (!isLetter(type[0]) || !isLetter(type[1]) || !isLetter(type[2]) || !isLetter(type[3])) return false;
    if (libdeflate_crc32(0, type, std::size_t{length} + 4) != bigEndian32(payload + length)) return false;
    pos += 12 + std::size_t{length};
    if (!have_header) {
      if (!isType(type, "IHDR") || !readHeader(payload, length, header) || !takes(header, want)) return false;
      have_header = true;
      continue;
    }
    if (isType(type, "IDAT")) {
      if (data_done) return false;  // image data split by other chunks
      in_data = true;
      stream.insert(stream.end(), payload, payload + length);
      continue;
    }
    if (in_data) data_done = true;
    if (isType(type, "IEND")) return data_done && length == 0;
    // A palette, transparency or any other critical chunk changes what the pixels mean.
    if (isType(type, "tRNS") || (type[0] & 0x20) == 0) return false;
  }
}

struct FreeDecompressor {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

/// Inflates the zlib stream into exactly `expected` bytes, consuming all of it (its Adler-32
/// checked by libdeflate).
bool inflateExactly(const std::vector<std::uint8_t>& stream, std::vector<std::uint8_t>& out, std::size_t expected) {
  thread_local std::unique_ptr<libdeflate_decompressor, FreeDecompressor> decompressor(libdeflate_alloc_decompressor());
  if (!decompressor) return false;
  out.resize(expected);
  std::size_t consumed = 0;
  const libdeflate_result r =
      libdeflate_zlib_decompress_ex(decompressor.get(), stream.data(), stream.size(), out.data(), expected, &consumed, nullptr);
  return r == LIBDEFLATE_SUCCESS && consumed == stream.size();
}

int paeth(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return pa <= pb && pa <= pc ? a : (pb <= pc ? b : c);
}

/// Undoes the Sub filter of one row: each byte plus the byte one pixel before it. The
/// running pixel is kept in registers, so that no byte waits for the store of the one
/// before (OpenCV writes its PNGs, the masks among them, with Sub on every row).
template <std::size_t kBpp>
void undoSub(std::uint8_t* cur, std::size_t row_bytes) {
  std::uint8_t pixel[kBpp];
  for (std::size_t k = 0; k < kBpp; ++k) pixel[k] = cur[k];
  for (std::size_t i = kBpp; i < row_bytes; i += kBpp)
    for (std::size_t k = 0; k < kBpp; ++k) cur[i + k] = pixel[k] = static_cast<std::uint8_t>(pixel[k] + cur[i + k]);
}

void undoSub(std::uint8_t* cur, std::size_t row_bytes, std::size_t bpp) {
  switch (bpp) {  // row_bytes is a multiple of bpp
    case 1: undoSub<1>(cur, row_bytes); break;
    case 3: undoSub<3>(cur, row_bytes); break;
    default: undoSub<4>(cur, row_bytes); break;
  }
}

/// Undoes the five PNG row filters in place: each row is a filter byte then row_bytes
/// bytes; the row above the first is zeros. False for an unknown filter type.
bool unfilter(std::uint8_t* rows, std::size_t height, std::size_t row_bytes, std::size_t bpp) {
  const std::vector<std::uint8_t> zeros(row_bytes, 0);
  for (std::size_t y = 0; y < height; ++y) {
    std::uint8_t* row = rows + y * (row_bytes + 1);
    std::uint8_t* cur = row + 1;
    const std::uint8_t* up = y == 0 ? zeros.data() : cur - (row_bytes + 1);
    switch (row[0]) {
      case 0: break;
      case 1: undoSub(cur, row_bytes, bpp); break;
      case 2:
        for (std::size_t i = 0; i < row_bytes; ++i) cur[i] = static_cast<std::uint8_t>(cur[i] + up[i]);
        break;
      case 3:
        for (std::size_t i = 0; i < bpp; ++i) cur[i] = static_cast<std::uint8_t>(cur[i] + (up[i] >> 1));
        for (std::size_t i = bpp; i < row_bytes; ++i) cur[i] = static_cast<std::uint8_t>(cur[i] + ((cur[i - bpp] + up[i]) >> 1));
        break;
      case 4:
        for (std::size_t i = 0; i < bpp; ++i) cur[i] = static_cast<std::uint8_t>(cur[i] + up[i]);
        for (std::size_t i = bpp; i < row_bytes; ++i)
          cur[i] = static_cast<std::uint8_t>(cur[i] + paeth(cur[i - bpp], up[i], up[i - bpp]));
        break;
      default: return false;
    }
  }
  return true;
}

/// The unfiltered rows as the Mat decodeImage gives: BGR or BGRA order, alpha dropped
/// and gray replicated for Color.
cv::Mat toMat(const std::uint8_t* rows, const Header& h, ImageChannels want) {
  const int out_channels = want == ImageChannels::Color ? 3 : (want == ImageChannels::Gray ? 1 : h.channels);
  cv::Mat image(static_cast<int>(h.height), static_cast<int>(h.width), CV_8UC(out_channels));
  const std::size_t row_bytes = h.rowBytes();
  for (int y = 0; y < image.rows; ++y) {
    const std::uint8_t* src = rows + static_cast<std::size_t>(y) * (row_bytes + 1) + 1;
    std::uint8_t* dst = image.ptr<std::uint8_t>(y);
    const int w = image.cols;
    if (h.channels == out_channels && h.channels == 1) {
      std::memcpy(dst, src, row_bytes);
    } else if (h.channels == 1) {  // gray to BGR
      for (int u = 0; u < w; ++u) dst[3 * u] = dst[3 * u + 1] = dst[3 * u + 2] = src[u];
    } else {  // RGB(A) to BGR(A)
      const int in = h.channels;
      for (int u = 0; u < w; ++u) {
        dst[out_channels * u] = src[in * u + 2];
        dst[out_channels * u + 1] = src[in * u + 1];
        dst[out_channels * u + 2] = src[in * u];
        if (out_channels == 4) dst[4 * u + 3] = src[4 * u + 3];
      }
    }
  }
  return image;
}

void releaseIfLarge(std::vector<std::uint8_t>& buffer) {
  if (buffer.capacity() > kKeptBufferBytes) std::vector<std::uint8_t>().swap(buffer);
}

}  // namespace

bool decodePngDirect(const std::uint8_t* data, std::size_t size, ImageChannels want, cv::Mat& out) {
  out.release();
  thread_local std::vector<std::uint8_t> stream, filtered;
  Header h;
  bool ok = gatherImageData(data, size, want, h, stream);
  const std::size_t row_bytes = h.rowBytes();
  ok = ok && inflateExactly(stream, filtered, h.height * (row_bytes + 1));
  ok = ok && unfilter(filtered.data(), h.height, row_bytes, static_cast<std::size_t>(h.channels));
  if (ok) out = toMat(filtered.data(), h, want);
  releaseIfLarge(stream);
  releaseIfLarge(filtered);
  return ok;
}

}  // namespace semesh::detail
