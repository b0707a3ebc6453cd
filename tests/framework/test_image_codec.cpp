// semesh's PNG/JPEG decoding against OpenCV's own (cv::imdecode), the reference the stages
// used before: the same pixels for every kind of PNG and JPEG and every ImageChannels.
#include <cstring>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <png.h>

#include "semesh/errors.hpp"
#include "semesh/util/image_codec.hpp"
#include "test_support.hpp"

using namespace semesh;

namespace {

cv::Mat pattern(int type) {
  cv::Mat m(37, 53, type);  // odd sizes: rows are not multiples of anything
  cv::RNG rng(7);
  rng.fill(m, cv::RNG::UNIFORM, 0, CV_MAT_DEPTH(type) == CV_16U ? 65536 : 256);
  return m;
}

std::vector<std::uint8_t> encode(const std::string& ext, const cv::Mat& m, const std::vector<int>& params = {}) {
  std::vector<std::uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(ext, m, bytes, params));
  return bytes;
}

void appendBytes(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}

/// Writes the pixels (rows of row_bytes) and ends the PNG.
void writePixelsAndEnd(png_structp png, png_infop info, std::vector<png_byte>& pixels, int h, int row_bytes) {
  std::vector<png_bytep> rows(static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y) rows[static_cast<std::size_t>(y)] = pixels.data() + y * row_bytes;
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
}

/// PNG kinds OpenCV does not write: palette (with and without transparency), gray + alpha, interlaced.
std::vector<std::uint8_t> pngByHand(int color_type, bool transparency, bool interlaced) {
  std::vector<std::uint8_t> out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  const int w = 29, h = 17;
  png_set_write_fn(png, &out, appendBytes, nullptr);
  png_set_IHDR(png, info, w, h, 8, color_type, interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  std::vector<png_color> palette(16);
  std::vector<png_byte> alpha(16);
  for (int i = 0; i < 16; ++i) {
    palette[i] = png_color{static_cast<png_byte>(i * 16), static_cast<png_byte>(255 - i * 9), static_cast<png_byte>(i * 5)};
    alpha[i] = static_cast<png_byte>(i * 17);
  }
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_PLTE(png, info, palette.data(), 16);
  if (transparency) png_set_tRNS(png, info, alpha.data(), 16, nullptr);
  png_write_info(png, info);
  const int channels = color_type == PNG_COLOR_TYPE_GRAY_ALPHA ? 2 : 1;
  std::vector<png_byte> pixels(static_cast<std::size_t>(w * h * channels));
  for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<png_byte>(color_type == PNG_COLOR_TYPE_PALETTE ? (i * 7) % 16 : (i * 37) % 256);
  writePixelsAndEnd(png, info, pixels, h, w * channels);
  return out;
}

/// An 8-bit PNG written by libpng with one row filter forced (PNG_FILTER_NONE ... PAETH,
/// or PNG_ALL_FILTERS for libpng's per-row choice): flat runs, as in masks, then noise.
std::vector<std::uint8_t> pngWithFilter(int color_type, int filter) {
  std::vector<std::uint8_t> out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  const int w = 41, h = 23;
  const int channels = color_type == PNG_COLOR_TYPE_RGB ? 3 : (color_type == PNG_COLOR_TYPE_RGB_ALPHA ? 4 : 1);
  png_set_write_fn(png, &out, appendBytes, nullptr);
  png_set_IHDR(png, info, w, h, 8, color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, filter);
  png_write_info(png, info);
  std::vector<png_byte> pixels(static_cast<std::size_t>(w * h * channels));
  cv::RNG rng(static_cast<std::uint64_t>(filter) * 31 + static_cast<std::uint64_t>(color_type));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w * channels; ++x)
      pixels[static_cast<std::size_t>(y * w * channels + x)] =
          static_cast<png_byte>(y < h / 2 ? (x / (5 * channels)) * 40 + x % channels : rng.uniform(0, 256));
  writePixelsAndEnd(png, info, pixels, h, w * channels);
  return out;
}

void expectSameAsOpenCv(const std::vector<std::uint8_t>& bytes, const std::string& name) {
  const struct { ImageChannels ours; int flags; const char* what; } modes[] = {
      {ImageChannels::AsStored, cv::IMREAD_UNCHANGED, "as stored"},
      {ImageChannels::Color, cv::IMREAD_COLOR, "colour"},
      {ImageChannels::Gray, cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH, "gray"}};
  for (const auto& m : modes) {
    SCOPED_TRACE(name + ", " + m.what);
    const cv::Mat reference = cv::imdecode(bytes, m.flags);
    ASSERT_FALSE(reference.empty());
    const cv::Mat ours = decodeImage(bytes.data(), bytes.size(), m.ours, name);
    ASSERT_EQ(ours.type(), reference.type());
    ASSERT_EQ(ours.size(), reference.size());
    EXPECT_EQ(cv::norm(ours, reference, cv::NORM_INF), 0.0);
  }
}

}  // namespace

TEST(ImageCodec, PngPixelsAreOpenCvsForEveryKindOfPng) {
  for (int type : {CV_8UC1, CV_16UC1, CV_8UC3, CV_16UC3, CV_8UC4, CV_16UC4})
    expectSameAsOpenCv(encode(".png", pattern(type)), "png type " + std::to_string(type));
  expectSameAsOpenCv(encode(".png", pattern(CV_8UC1) > 128, {cv::IMWRITE_PNG_BILEVEL, 1}), "1-bit png");
  expectSameAsOpenCv(pngByHand(PNG_COLOR_TYPE_PALETTE, false, false), "palette png");
  expectSameAsOpenCv(pngByHand(PNG_COLOR_TYPE_PALETTE, true, false), "palette png with transparency");
  expectSameAsOpenCv(pngByHand(PNG_COLOR_TYPE_GRAY_ALPHA, false, false), "gray + alpha png");
  expectSameAsOpenCv(pngByHand(PNG_COLOR_TYPE_GRAY, false, true), "interlaced png");
}

// Masks and label images take a direct path (libdeflate, png_direct.hpp): every row filter
// must come out as OpenCV's libpng decoding gives it.
TEST(ImageCodec, EveryPngRowFilterGivesOpenCvsPixels) {
  const struct { int filter; const char* name; } filters[] = {{PNG_FILTER_NONE, "none"}, {PNG_FILTER_SUB, "sub"},
      {PNG_FILTER_UP, "up"}, {PNG_FILTER_AVG, "average"}, {PNG_FILTER_PAETH, "paeth"}, {PNG_ALL_FILTERS, "adaptive"}};
  for (int colour : {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA})
    for (const auto& f : filters) expectSameAsOpenCv(pngWithFilter(colour, f.filter), std::string("filter ") + f.name + ", colour type " + std::to_string(colour));
}

TEST(ImageCodec, JpegPixelsAreOpenCvsForColourAndGray) {
  cv::Mat smooth(48, 64, CV_8UC3);  // JPEG's own kind of picture: gradients, not noise
  for (int v = 0; v < smooth.rows; ++v)
    for (int u = 0; u < smooth.cols; ++u) smooth.at<cv::Vec3b>(v, u) = cv::Vec3b(u * 4, v * 5, (u + v) * 2);
  expectSameAsOpenCv(encode(".jpg", smooth, {cv::IMWRITE_JPEG_QUALITY, 92}), "colour jpeg");
  cv::Mat gray;
  cv::extractChannel(smooth, gray, 1);
  expectSameAsOpenCv(encode(".jpg", gray, {cv::IMWRITE_JPEG_QUALITY, 80}), "gray jpeg");
}

TEST(ImageCodec, DamagedImagesAreErrorsNamingTheSource) {
  auto message = [](const std::vector<std::uint8_t>& bytes) {
    try {
      decodeImage(bytes.data(), bytes.size(), ImageChannels::Color, "camera/frame_7");
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string("decoded");
  };
  std::vector<std::uint8_t> png = encode(".png", pattern(CV_8UC3));
  png.resize(png.size() / 2);
  EXPECT_NE(message(png).find("camera/frame_7"), std::string::npos) << message(png);
  EXPECT_NE(message(png).find("truncated"), std::string::npos) << message(png);
  std::vector<std::uint8_t> jpeg = encode(".jpg", pattern(CV_8UC3));
  jpeg.resize(jpeg.size() * 9 / 10);  // inside the entropy-coded data: libjpeg would fill in gray
  EXPECT_NE(message(jpeg).find("truncated"), std::string::npos) << message(jpeg);
  jpeg.resize(200);  // before the scan starts
  EXPECT_NE(message(jpeg).find("cannot decode the JPEG"), std::string::npos) << message(jpeg);
  EXPECT_NE(message({'G', 'I', 'F', '8', '9', 'a', 0, 0, 0}).find("not a PNG or JPEG"), std::string::npos);
  EXPECT_NE(message({}).find("empty"), std::string::npos);
  png = encode(".png", pattern(CV_8UC3));
  png[40] ^= 0xFF;  // inside the image data: its checksum no longer matches
  EXPECT_NE(message(png).find("cannot decode the PNG"), std::string::npos) << message(png);
  // The same damage where the direct path would take the image: a flipped byte in the
  // image data, an image data chunk cut short, the file cut after the image data.
  const std::vector<std::uint8_t> mask_like = pngWithFilter(PNG_COLOR_TYPE_RGB, PNG_ALL_FILTERS);
  for (std::size_t at : {std::size_t{60}, mask_like.size() - 20}) {
    std::vector<std::uint8_t> damaged = mask_like;
    damaged[at] ^= 0x5A;
    EXPECT_NE(message(damaged).find("cannot decode the PNG"), std::string::npos) << "byte " << at << ": " << message(damaged);
  }
  for (std::size_t keep : {mask_like.size() / 2, mask_like.size() - 12}) {
    std::vector<std::uint8_t> cut(mask_like.begin(), mask_like.begin() + static_cast<std::ptrdiff_t>(keep));
    EXPECT_NE(message(cut).find("cannot decode the PNG"), std::string::npos) << "cut at " << keep << ": " << message(cut);
  }
}

TEST(ImageCodec, ReadsFilesAndNamesAMissingOne) {
  test::TempDir dir;
  const cv::Mat m = pattern(CV_16UC1);
  ASSERT_TRUE(cv::imwrite(dir.file("labels.png"), m));
  const cv::Mat back = readImageFile(dir.file("labels.png"), ImageChannels::Gray);
  ASSERT_EQ(back.type(), CV_16UC1);
  EXPECT_EQ(cv::norm(back, m, cv::NORM_INF), 0.0);
  try {
    readImageFile(dir.file("missing.png"), ImageChannels::Gray);
    FAIL() << "a missing file decoded";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.png"), std::string::npos);
  }
}
