#include "semesh/util/image_codec.hpp"

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

// libjpeg's header needs FILE and size_t declared first.
#include <jpeglib.h>
#include <jerror.h>  // the warning codes
#include <png.h>

#include "png_direct.hpp"
#include "semesh/errors.hpp"

namespace semesh {

namespace {

// Both libraries report errors through a callback that must not return; it jumps back to
// the decoding function, which then throws. Nothing between the jump and its target has a
// destructor to skip: the jumps leave C frames of the libraries only.

struct PngInput {
  const std::uint8_t* data;
  std::size_t size;
  std::size_t pos;
  char message[256];
};

void pngError(png_structp png, png_const_charp message) {
  auto* in = static_cast<PngInput*>(png_get_error_ptr(png));
  std::snprintf(in->message, sizeof in->message, "%s", message);
  std::longjmp(png_jmpbuf(png), 1);
}

void pngWarning(png_structp, png_const_charp) {}  // ancillary-chunk trouble: the pixels are still good

void pngRead(png_structp png, png_bytep out, png_size_t n) {
  auto* in = static_cast<PngInput*>(png_get_io_ptr(png));
  if (n > in->size - in->pos) png_error(png, "the data ends inside the image (truncated)");
  std::memcpy(out, in->data + in->pos, n);
  in->pos += n;
}

/// The OpenCV type an image of this PNG header decodes to with `want` (OpenCV's rules: a
/// transparency chunk makes a colour image BGRA, gray stays one channel).
int pngTargetType(int color_type, int bit_depth, bool has_trns, ImageChannels want) {
  const int depth = bit_depth == 16 ? CV_16U : CV_8U;
  switch (want) {
    case ImageChannels::Color: return CV_8UC3;
    case ImageChannels::Gray: return CV_MAKETYPE(depth, 1);
    case ImageChannels::AsStored: break;
  }
  int channels = 1;
  if (color_type == PNG_COLOR_TYPE_RGB || color_type == PNG_COLOR_TYPE_PALETTE) channels = has_trns ? 4 : 3;
  else if (color_type == PNG_COLOR_TYPE_GRAY_ALPHA || color_type == PNG_COLOR_TYPE_RGB_ALPHA) channels = 4;
  return CV_MAKETYPE(depth, channels);
}

cv::Mat decodePng(const std::uint8_t* data, std::size_t size, ImageChannels want, const std::string& what) {
  cv::Mat direct;  // the common kinds, several times faster (png_direct.hpp); libpng for the rest
  if (detail::decodePngDirect(data, size, want, direct)) return direct;
  PngInput in{data, size, 0, {}};
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &in, pngError, pngWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw DataError(what, "cannot decode the PNG: out of memory");
  }
  cv::Mat image;
  std::vector<png_bytep> rows;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw DataError(what, std::string("cannot decode the PNG: ") + in.message);
  }
  png_set_read_fn(png, &in, pngRead);
  png_read_info(png, info);
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
  png_get_IHDR(png, info, &width, &height, &bit_depth, &color_type, nullptr, nullptr, nullptr);
  const bool has_trns = png_get_valid(png, info, PNG_INFO_tRNS) != 0;
  const int type = pngTargetType(color_type, bit_depth, has_trns, want);
  const int channels = CV_MAT_CN(type);

  // The transformations OpenCV asks libpng for, so that the pixels are the same.
  if (CV_MAT_DEPTH(type) == CV_8U && bit_depth == 16) png_set_strip_16(png);
  else if (bit_depth == 16) png_set_swap(png);  // PNG is big-endian, the Mat little-endian
  if (channels < 4) png_set_strip_alpha(png);
  else png_set_tRNS_to_alpha(png);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if ((color_type & PNG_COLOR_MASK_COLOR) == 0 && bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if ((color_type & PNG_COLOR_MASK_COLOR) && channels > 1) png_set_bgr(png);
  else if (channels > 1) png_set_gray_to_rgb(png);
  else png_set_rgb_to_gray(png, 1, 0.299, 0.587);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);

  image.create(static_cast<int>(height), static_cast<int>(width), type);
  if (png_get_rowbytes(png, info) != image.cols * image.elemSize()) png_error(png, "unexpected row size after conversion");
  rows.resize(height);
  for (png_uint_32 y = 0; y < height; ++y) rows[y] = image.ptr<png_byte>(static_cast<int>(y));
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return image;
}

struct JpegErrors {
  jpeg_error_mgr manager;  // first: libjpeg hands back a pointer to it
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
  bool truncated;
};

void jpegError(j_common_ptr cinfo) {
  auto* errors = reinterpret_cast<JpegErrors*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, errors->message);
  std::longjmp(errors->jump, 1);
}

/// Warnings (extraneous bytes between markers, say) leave the pixels good, except one: at a
/// premature end libjpeg fills the missing rows with gray, and those must not pass as an image.
void jpegMessage(j_common_ptr cinfo, int level) {
  if (level == -1 && cinfo->err->msg_code == JWRN_JPEG_EOF) reinterpret_cast<JpegErrors*>(cinfo->err)->truncated = true;
}

cv::Mat decodeJpeg(const std::uint8_t* data, std::size_t size, ImageChannels want, const std::string& what) {
  jpeg_decompress_struct cinfo{};
  JpegErrors errors{};
  cinfo.err = jpeg_std_error(&errors.manager);
  errors.manager.error_exit = jpegError;
  errors.manager.emit_message = jpegMessage;
  cv::Mat image;
  if (setjmp(errors.jump)) {
    jpeg_destroy_decompress(&cinfo);
    throw DataError(what, std::string("cannot decode the JPEG: ") + errors.message);
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, data, static_cast<unsigned long>(size));
  jpeg_read_header(&cinfo, TRUE);
  const bool colour = want == ImageChannels::Color || (want == ImageChannels::AsStored && cinfo.num_components > 1);
  cinfo.out_color_space = colour ? JCS_EXT_BGR : JCS_GRAYSCALE;  // as OpenCV asks (CMYK: unsupported)
  jpeg_start_decompress(&cinfo);
  image.create(static_cast<int>(cinfo.output_height), static_cast<int>(cinfo.output_width), colour ? CV_8UC3 : CV_8UC1);
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = image.ptr<JSAMPLE>(static_cast<int>(cinfo.output_scanline));
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  if (errors.truncated) throw DataError(what, "cannot decode the JPEG: the data ends inside the image (truncated)");
  return image;
}

}  // namespace

cv::Mat decodeImage(const std::uint8_t* data, std::size_t size, ImageChannels channels, const std::string& what) {
  if (size >= 8 && png_sig_cmp(data, 0, 8) == 0) return decodePng(data, size, channels, what);
  if (size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF) return decodeJpeg(data, size, channels, what);
  throw DataError(what, size == 0 ? std::string("the image is empty") : std::string("not a PNG or JPEG image"));
}

cv::Mat readImageFile(const std::string& path, ImageChannels channels) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw DataError(path, "cannot open the image");
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(in.tellg()));
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size())))
    throw DataError(path, "cannot read the image");
  return decodeImage(bytes.data(), bytes.size(), channels, path);
}

}  // namespace semesh
