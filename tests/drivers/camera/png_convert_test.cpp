// The PNG writer (read back with libpng) and the tool-side converters.
#include <gtest/gtest.h>
#include <png.h>

#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "emask/drivers/camera.hpp"
#include "emask/drivers/camera/convert.hpp"
#include "emask/drivers/png.hpp"

namespace emask::drivers {
namespace {

struct Decoded {
    png_uint_32 width = 0, height = 0;
    int depth = 0, colour = 0;
    std::vector<std::vector<std::uint8_t>> rows;
};

// Reads a PNG back with libpng's simplest API (the test's independent check).
Decoded read_png(const std::string& path) {
    Decoded d;
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) return d;
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png_create_info_struct(png);
    png_init_io(png, f);
    png_read_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
    d.width = png_get_image_width(png, info);
    d.height = png_get_image_height(png, info);
    d.depth = png_get_bit_depth(png, info);
    d.colour = png_get_color_type(png, info);
    png_bytepp rows = png_get_rows(png, info);
    const std::size_t row_bytes = png_get_rowbytes(png, info);
    for (png_uint_32 y = 0; y < d.height; ++y) d.rows.emplace_back(rows[y], rows[y] + row_bytes);
    png_destroy_read_struct(&png, &info, nullptr);
    std::fclose(f);
    return d;
}

std::string temp_path(const std::string& name) {
    return (std::filesystem::temp_directory_path() / ("emask_png_" + std::to_string(::getpid()) + "_" + name))
        .string();
}

TEST(CameraPngWriter, Gray8WithPaddedStride) {
    // 3x2 pixels in rows of 5 bytes: the padding must not reach the file.
    const std::uint8_t px[] = {1, 2, 3, 0xee, 0xee, 4, 5, 6, 0xee, 0xee};
    const std::string path = temp_path("g8.png");
    ASSERT_TRUE(write_png(path, PngImage{px, 3, 2, 5, PngPixel::kGray8}));
    const Decoded d = read_png(path);
    EXPECT_EQ(d.width, 3U);
    EXPECT_EQ(d.height, 2U);
    EXPECT_EQ(d.depth, 8);
    EXPECT_EQ(d.colour, PNG_COLOR_TYPE_GRAY);
    ASSERT_EQ(d.rows.size(), 2U);
    EXPECT_EQ(d.rows[0], (std::vector<std::uint8_t>{1, 2, 3}));
    EXPECT_EQ(d.rows[1], (std::vector<std::uint8_t>{4, 5, 6}));
    EXPECT_FALSE(std::filesystem::exists(path + ".part"));
    std::filesystem::remove(path);
}

TEST(CameraPngWriter, Gray16IsBigEndianInTheFile) {
    const std::uint16_t px[] = {0x1234, 0xabcd};
    const std::string path = temp_path("g16.png");
    ASSERT_TRUE(
        write_png(path, PngImage{reinterpret_cast<const std::uint8_t*>(px), 2, 1, 4, PngPixel::kGray16}));
    const Decoded d = read_png(path);
    EXPECT_EQ(d.depth, 16);
    ASSERT_EQ(d.rows.size(), 1U);
    EXPECT_EQ(d.rows[0], (std::vector<std::uint8_t>{0x12, 0x34, 0xab, 0xcd}));
    std::filesystem::remove(path);
}

TEST(CameraPngWriter, Rgb8) {
    const std::uint8_t px[] = {255, 0, 0, 0, 255, 0};
    const std::string path = temp_path("rgb.png");
    ASSERT_TRUE(write_png(path, PngImage{px, 2, 1, 6, PngPixel::kRgb8}));
    const Decoded d = read_png(path);
    EXPECT_EQ(d.colour, PNG_COLOR_TYPE_RGB);
    ASSERT_EQ(d.rows.size(), 1U);
    EXPECT_EQ(d.rows[0], (std::vector<std::uint8_t>{255, 0, 0, 0, 255, 0}));
    std::filesystem::remove(path);
}

TEST(CameraPngWriter, ErrorsNameTheFileAndLeaveNothing) {
    const std::uint8_t px[4] = {};
    const std::string missing_dir = "/nonexistent-emask-dir/out.png";
    const Status no_dir = write_png(missing_dir, PngImage{px, 2, 2, 2, PngPixel::kGray8});
    EXPECT_EQ(no_dir.code(), StatusCode::kNotFound);
    EXPECT_NE(no_dir.message().find(missing_dir), std::string::npos) << no_dir.message();
    const std::string path = temp_path("bad.png");
    const Status stride = write_png(path, PngImage{px, 2, 2, 1, PngPixel::kGray8});
    EXPECT_EQ(stride.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(stride.message().find(path), std::string::npos);
    EXPECT_EQ(write_png(path, PngImage{nullptr, 2, 2, 2, PngPixel::kGray8}).code(),
              StatusCode::kInvalidArgument);
    EXPECT_EQ(write_png(path, PngImage{px, 0, 2, 2, PngPixel::kGray8}).code(), StatusCode::kInvalidArgument);
    EXPECT_FALSE(std::filesystem::exists(path));
    EXPECT_FALSE(std::filesystem::exists(path + ".part"));
}

// Decodes PNG bytes from memory with libpng's simplified API (independent of the encoder).
std::vector<std::uint8_t> decode_png_bytes(const std::vector<std::uint8_t>& bytes, std::uint32_t format,
                                           png_image& image) {
    image = {};
    image.version = PNG_IMAGE_VERSION;
    if (png_image_begin_read_from_memory(&image, bytes.data(), bytes.size()) == 0) return {};
    image.format = format;
    std::vector<std::uint8_t> pixels(PNG_IMAGE_SIZE(image));
    if (png_image_finish_read(&image, nullptr, pixels.data(), 0, nullptr) == 0) return {};
    return pixels;
}

TEST(CameraPngEncode, InMemoryGray8RoundTripsAndMatchesTheFileWriter) {
    // 3x2 pixels in rows of 5 bytes: the padding must not reach the bytes.
    const std::uint8_t px[] = {1, 2, 3, 0xee, 0xee, 4, 5, 6, 0xee, 0xee};
    const PngImage image{px, 3, 2, 5, PngPixel::kGray8};
    auto encoded = encode_png(image);
    ASSERT_TRUE(encoded) << encoded.status().message();
    ASSERT_GE(encoded->size(), 8U);
    EXPECT_EQ((std::vector<std::uint8_t>(encoded->begin(), encoded->begin() + 8)),
              (std::vector<std::uint8_t>{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'}));
    png_image decoded{};
    EXPECT_EQ(decode_png_bytes(*encoded, PNG_FORMAT_GRAY, decoded),
              (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6}));
    EXPECT_EQ(decoded.width, 3U);
    EXPECT_EQ(decoded.height, 2U);
    // Same libpng settings as write_png: the bytes are identical to the file's.
    const std::string path = temp_path("mem.png");
    ASSERT_TRUE(write_png(path, image));
    std::FILE* f = std::fopen(path.c_str(), "rb");
    ASSERT_NE(f, nullptr);
    std::vector<std::uint8_t> file_bytes(encoded->size() + 16);
    file_bytes.resize(std::fread(file_bytes.data(), 1, file_bytes.size(), f));
    std::fclose(f);
    std::filesystem::remove(path);
    EXPECT_EQ(file_bytes, *encoded);
}

TEST(CameraPngEncode, InMemoryGray16AndRgb8) {
    const std::uint16_t g16[] = {0x1234, 0xabcd};
    auto encoded16 =
        encode_png(PngImage{reinterpret_cast<const std::uint8_t*>(g16), 2, 1, 4, PngPixel::kGray16});
    ASSERT_TRUE(encoded16);
    png_image d16{};
    const std::vector<std::uint8_t> linear = decode_png_bytes(*encoded16, PNG_FORMAT_LINEAR_Y, d16);
    ASSERT_EQ(linear.size(), 4U);
    std::uint16_t samples[2] = {};
    std::memcpy(samples, linear.data(), sizeof samples);  // 16-bit linear read back unchanged, host order
    EXPECT_EQ(samples[0], 0x1234);
    EXPECT_EQ(samples[1], 0xabcd);
    const std::uint8_t rgb[] = {255, 0, 0, 0, 255, 0, 0xee};
    auto encoded_rgb = encode_png(PngImage{rgb, 2, 1, 7, PngPixel::kRgb8});
    ASSERT_TRUE(encoded_rgb);
    png_image drgb{};
    EXPECT_EQ(decode_png_bytes(*encoded_rgb, PNG_FORMAT_RGB, drgb),
              (std::vector<std::uint8_t>{255, 0, 0, 0, 255, 0}));
}

TEST(CameraPngEncode, InMemoryErrorsAreInvalidArgument) {
    const std::uint8_t px[4] = {};
    auto no_data = encode_png(PngImage{nullptr, 2, 2, 2, PngPixel::kGray8});
    ASSERT_FALSE(no_data);
    EXPECT_EQ(no_data.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(no_data.status().message().find("png:"), std::string::npos) << no_data.status().message();
    auto stride = encode_png(PngImage{px, 2, 2, 1, PngPixel::kGray8});
    ASSERT_FALSE(stride);
    EXPECT_EQ(stride.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(stride.status().message().find("stride 1"), std::string::npos) << stride.status().message();
    auto empty = encode_png(PngImage{px, 0, 2, 2, PngPixel::kGray8});
    ASSERT_FALSE(empty);
    EXPECT_EQ(empty.status().code(), StatusCode::kInvalidArgument);
}

FrameView view(PixelFormat f, std::uint32_t w, std::uint32_t h, std::initializer_list<PlaneView> planes) {
    FrameView v;
    v.format = f;
    v.width_px = w;
    v.height_px = h;
    for (const PlaneView& p : planes) v.planes[v.plane_count++] = p;
    return v;
}

TEST(CameraConvert, LumaInPlaceAndPackedCopies) {
    // YUYV 2x1: Y0=16 (black), Y1=235 (white), neutral chroma.
    const std::uint8_t yuyv[] = {16, 128, 235, 128, 0xee, 0xee};
    const FrameView v = view(PixelFormat::kYuyv, 2, 1, {PlaneView{yuyv, 6, 6}});
    auto luma = v.luma8();
    ASSERT_TRUE(luma);
    EXPECT_EQ(luma->at(1, 0), 235);
    std::vector<std::uint8_t> out;
    ASSERT_TRUE(copy_gray8(v, out));
    EXPECT_EQ(out, (std::vector<std::uint8_t>{16, 235}));
    ASSERT_TRUE(copy_rgb8(v, out));
    EXPECT_EQ(out, (std::vector<std::uint8_t>{0, 0, 0, 255, 255, 255}));
    EXPECT_EQ(copy_gray16(v, out).code(), StatusCode::kUnsupported);
}

TEST(CameraConvert, Nv12AndYuv420ChromaAndBgr) {
    // 2x2, one chroma sample: pure red in BT.601 limited range is about
    // Y=81, U=90, V=240.
    const std::uint8_t y[] = {81, 81, 81, 81};
    const std::uint8_t uv[] = {90, 240};
    const std::uint8_t u[] = {90};
    const std::uint8_t vv[] = {240};
    std::vector<std::uint8_t> out;
    ASSERT_TRUE(copy_rgb8(view(PixelFormat::kNv12, 2, 2, {PlaneView{y, 2, 4}, PlaneView{uv, 2, 2}}), out));
    ASSERT_EQ(out.size(), 12U);
    EXPECT_GE(out[0], 250);
    EXPECT_LE(out[1], 5);
    EXPECT_LE(out[2], 5);
    std::vector<std::uint8_t> out420;
    ASSERT_TRUE(copy_rgb8(
        view(PixelFormat::kYuv420, 2, 2, {PlaneView{y, 2, 4}, PlaneView{u, 1, 1}, PlaneView{vv, 1, 1}}),
        out420));
    EXPECT_EQ(out420, out);
    const std::uint8_t bgr[] = {10, 20, 30};
    ASSERT_TRUE(copy_rgb8(view(PixelFormat::kBgr888, 1, 1, {PlaneView{bgr, 3, 3}}), out));
    EXPECT_EQ(out, (std::vector<std::uint8_t>{30, 20, 10}));
    const std::uint8_t mono16[] = {0x00, 0x80};  // 0x8000 little-endian
    ASSERT_TRUE(copy_gray8(view(PixelFormat::kMono16, 1, 1, {PlaneView{mono16, 2, 2}}), out));
    EXPECT_EQ(out, (std::vector<std::uint8_t>{0x80}));
    EXPECT_EQ(copy_gray8(FrameView{}, out).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace emask::drivers
