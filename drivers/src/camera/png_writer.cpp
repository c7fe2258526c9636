#include <png.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "emask/drivers/png.hpp"

namespace emask::drivers {
namespace {

struct PngError {
    char message[256];
};

void on_png_error(png_structp png, png_const_charp message) {
    auto* err = static_cast<PngError*>(png_get_error_ptr(png));
    std::snprintf(err->message, sizeof err->message, "%s", message != nullptr ? message : "libpng error");
    png_longjmp(png, 1);
}

void on_png_warning(png_structp /*png*/, png_const_charp /*message*/) {}

std::uint32_t bytes_per_pixel(PngPixel pixel) noexcept {
    switch (pixel) {
        case PngPixel::kGray8: return 1;
        case PngPixel::kGray16: return 2;
        case PngPixel::kRgb8: return 3;
    }
    return 1;
}

bool host_is_little_endian() noexcept {
    const std::uint16_t probe = 1;
    std::uint8_t first = 0;
    std::memcpy(&first, &probe, 1);
    return first == 1;
}

// Where the encoded bytes go: a FILE or a growing buffer.
struct PngTarget {
    std::FILE* file = nullptr;
    std::vector<std::uint8_t>* buffer = nullptr;
};

void append_to_buffer(png_structp png, png_bytep data, png_size_t length) {
    auto* buffer = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
    bool grown = true;
    try {
        buffer->insert(buffer->end(), data, data + length);
    } catch (const std::bad_alloc&) {
        grown = false;
    }
    // Outside the handler: png_error longjmps, which must not leave a catch block.
    if (!grown) png_error(png, "out of memory for the encoded image");
}

void flush_buffer(png_structp /*png*/) {}

// libpng reports errors by longjmp: only trivially destructible locals live
// in this function, so the jump skips no destructor.
bool encode(const PngTarget& target, const PngImage& image, PngError& err) {
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, on_png_error, on_png_warning);
    if (png == nullptr) {
        std::snprintf(err.message, sizeof err.message, "libpng: cannot create a write struct");
        return false;
    }
    png_infop info = png_create_info_struct(png);
    if (info == nullptr) {
        png_destroy_write_struct(&png, nullptr);
        std::snprintf(err.message, sizeof err.message, "libpng: cannot create an info struct");
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return false;
    }
    if (target.file != nullptr)
        png_init_io(png, target.file);
    else
        png_set_write_fn(png, target.buffer, append_to_buffer, flush_buffer);
    png_set_user_limits(png, 0x7fffffff, 0x7fffffff);  // panoramas exceed the 1M px default
    const int colour = image.pixel == PngPixel::kRgb8 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY;
    const int depth = image.pixel == PngPixel::kGray16 ? 16 : 8;
    png_set_IHDR(png, info, image.width_px, image.height_px, depth, colour, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    if (depth == 16 && host_is_little_endian()) png_set_swap(png);  // PNG samples are big-endian
    for (std::uint32_t y = 0; y < image.height_px; ++y)
        png_write_row(png, image.data + static_cast<std::size_t>(y) * image.stride_bytes);
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return true;
}

// The argument checks shared by write_png and encode_png; `what` names the target.
Status check_image(const std::string& what, const PngImage& image) {
    if (image.data == nullptr) return Status(StatusCode::kInvalidArgument, what + ": no pixel data");
    if (image.width_px == 0 || image.height_px == 0 || image.width_px > 0x7fffffffU ||
        image.height_px > 0x7fffffffU)
        return Status(StatusCode::kInvalidArgument, what + ": bad size " + std::to_string(image.width_px) +
                                                        "x" + std::to_string(image.height_px));
    const std::uint64_t row = static_cast<std::uint64_t>(image.width_px) * bytes_per_pixel(image.pixel);
    if (image.stride_bytes < row)
        return Status(StatusCode::kInvalidArgument, what + ": stride " + std::to_string(image.stride_bytes) +
                                                        " < row of " + std::to_string(row) + " bytes");
    return Status::ok();
}

}  // namespace

Status write_png(const std::string& path, const PngImage& image) {
    const std::string what = "png: " + path;
    if (Status bad = check_image(what, image); !bad) return bad;
    // Write beside the target and rename, so a failure leaves no half file.
    const std::string partial = path + ".part";
    std::FILE* file = std::fopen(partial.c_str(), "wb");
    if (file == nullptr) return Status::from_errno(errno, what + ": cannot create");
    PngError err{};
    const bool encoded = encode(PngTarget{file, nullptr}, image, err);
    const bool flushed = std::fflush(file) == 0;
    const int write_errno = errno;
    const bool closed = std::fclose(file) == 0;
    if (!encoded || !flushed || !closed) {
        std::remove(partial.c_str());
        if (!encoded) return Status(StatusCode::kIo, what + ": " + err.message);
        return Status::from_errno(write_errno != 0 ? write_errno : EIO, what + ": write failed");
    }
    if (std::rename(partial.c_str(), path.c_str()) != 0) {
        const int e = errno;
        std::remove(partial.c_str());
        return Status::from_errno(e, what + ": cannot rename " + partial);
    }
    return Status::ok();
}

Expected<std::vector<std::uint8_t>> encode_png(const PngImage& image) {
    const std::string what = "png: in-memory image";
    if (Status bad = check_image(what, image); !bad) return bad;
    std::vector<std::uint8_t> bytes;
    // Rarely more than the raw pixels: one reservation avoids most regrowth.
    bytes.reserve(static_cast<std::size_t>(image.stride_bytes) * image.height_px / 4 + 1024);
    PngError err{};
    if (!encode(PngTarget{nullptr, &bytes}, image, err))
        return Status(StatusCode::kIo, what + ": " + err.message);
    return bytes;
}

}  // namespace emask::drivers
