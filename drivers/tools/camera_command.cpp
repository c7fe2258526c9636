// emask-hw camera list|capture: look at a camera through the same driver
// the firmware uses, like `cam --list` / `rpicam-still`.
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "emask/drivers/camera.hpp"
#include "emask/drivers/camera/convert.hpp"
#include "emask/drivers/png.hpp"

namespace emask::hw {
namespace {

using namespace emask::drivers;

// Prints one plain line and ends the command with exit code 1.
[[noreturn]] void fail(const std::string& message) {
    std::cerr << message << "\n";
    throw CLI::RuntimeError(1);
}

// libcamera prints INFO/WARN lines (e.g. "No IPA found") on stderr; keep
// the tool's output readable unless the user asked for them. Called before
// libcamera is first used, while the tool is single-threaded.
void quiet_libcamera() { ::setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", /*overwrite=*/0); }

void print(const CameraInfo& info) {
    std::cout << info.url << "  " << info.description << "\n";
    for (const std::string& d : info.details) std::cout << "    " << d << "\n";
}

void run_list(const std::string& device) {
    quiet_libcamera();
    std::vector<std::string> schemes;
    std::string narrow;
    if (device.empty()) {
        for (std::string_view s : camera_schemes()) schemes.emplace_back(s);
    } else if (device.find(':') == std::string::npos) {
        schemes.push_back(device);  // a bare scheme: everything that backend sees
    } else {
        auto url = parse_device_url(device, "--device");
        if (!url) fail("camera: " + url.status().message());
        schemes.push_back(url->scheme);
        for (std::size_t i = 0; i < url->fields.size(); ++i) narrow += (i ? ":" : "") + url->fields[i];
    }
    std::size_t found = 0;
    bool failed = false;
    for (const std::string& scheme : schemes) {
        auto cams = list_cameras(scheme, narrow);
        if (!cams) {
            std::cerr << cams.status().message() << "\n";
            failed = true;
            continue;
        }
        for (const CameraInfo& info : *cams) print(info);
        found += cams->size();
        if (cams->empty()) std::cout << scheme << ": no cameras\n";
    }
    // Listing everything and finding nothing is an answer, not an error;
    // a named device that cannot be looked at is.
    if (failed && (!device.empty() || found == 0)) throw CLI::RuntimeError(1);
}

struct CaptureOptions {
    std::string device;
    std::string out;
    std::uint32_t width_px = 0;
    std::uint32_t height_px = 0;
    std::string format = "mono8";
    std::optional<std::uint32_t> exposure_us;
    std::optional<float> gain;
    std::uint32_t frames = 1;
    std::uint32_t timeout_ms = 2000;
};

PixelFormat wanted_format(const std::string& name) {
    if (name == "mono16") return PixelFormat::kMono16;
    if (name == "rgb") return PixelFormat::kRgb888;
    return PixelFormat::kMono8;
}

void save(const Frame& frame, const std::string& requested, const std::string& path) {
    const FrameView& v = frame.view();
    std::vector<std::uint8_t> pixels;
    PngImage image;
    image.width_px = v.width_px;
    image.height_px = v.height_px;
    Status s;
    if (v.format == PixelFormat::kMono16 && requested == "mono16") {
        s = copy_gray16(v, pixels);
        image.pixel = PngPixel::kGray16;
        image.stride_bytes = v.width_px * 2U;
    } else if (requested == "rgb") {
        s = copy_rgb8(v, pixels);
        image.pixel = PngPixel::kRgb8;
        image.stride_bytes = v.width_px * 3U;
    } else {
        s = copy_gray8(v, pixels);
        image.pixel = PngPixel::kGray8;
        image.stride_bytes = v.width_px;
    }
    if (!s) fail("camera: " + s.message());
    image.data = pixels.data();
    if (Status w = write_png(path, image); !w) fail("camera: " + w.message());
}

void run_capture(const CaptureOptions& o) {
    quiet_libcamera();
    auto url = parse_device_url(o.device, "--device");
    if (!url) fail("camera: " + url.status().message());
    auto opened = open_camera(*url, "--device");
    if (!opened) fail(opened.status().message());
    Camera& cam = **opened;

    CameraConfig config;
    config.width_px = o.width_px;
    config.height_px = o.height_px;
    config.format = wanted_format(o.format);
    config.exposure_us = o.exposure_us;
    config.analogue_gain = o.gain;
    auto checked = cam.validate(config);
    if (!checked) fail(checked.status().message());
    for (const std::string& note : checked->notes) std::cerr << "camera: " << note << "\n";
    if (Status s = cam.configure(config); !s) fail(s.message());
    const StreamFormat& sf = cam.stream_format();
    std::cout << cam.url() << ": " << sf.width_px << "x" << sf.height_px << " " << to_string(sf.format)
              << ", " << sf.buffer_count << " buffers, stride " << sf.planes[0].stride_bytes << " bytes\n";
    if (Status s = cam.start(); !s) fail(s.message());

    Frame last;
    for (std::uint32_t i = 0; i < o.frames; ++i) {
        auto frame = cam.next_frame(std::chrono::milliseconds(o.timeout_ms));
        if (!frame) fail(frame.status().message());
        const FrameMeta& m = frame->meta();
        std::cout << "frame " << m.sequence << "  mid_exposure_us " << m.mid_exposure_us << " ("
                  << to_string(m.timestamp_source) << ")  exposure_us " << m.exposure_us << "  gain "
                  << m.analogue_gain << "  dropped_before " << m.dropped_before << "\n";
        last = std::move(*frame);  // keeps one buffer; the previous one goes back
    }
    save(last, o.format, o.out);
    last.release();
    const CameraStats st = cam.stats();
    if (Status s = cam.stop(); !s) fail(s.message());
    std::cout << "wrote " << o.out << " (" << st.frames_delivered << " frames, " << st.frames_dropped
              << " dropped, " << st.error_buffers << " corrupt)\n";
}

}  // namespace

void add_camera_command(CLI::App& app) {
    CLI::App* cmd = app.add_subcommand("camera", "List cameras, capture a frame to PNG");
    cmd->require_subcommand(1);

    auto device = std::make_shared<std::string>();
    CLI::App* list = cmd->add_subcommand("list", "List the cameras each backend sees (v4l2, libcamera)");
    list->add_option("--device", *device, "Only this URL (v4l2:/dev/video0, libcamera:0) or backend (v4l2)");
    list->callback([device] { run_list(*device); });

    auto o = std::make_shared<CaptureOptions>();
    CLI::App* cap = cmd->add_subcommand("capture", "Capture frames and write the last one as PNG");
    cap->add_option("--device", o->device, "Camera URL, e.g. v4l2:/dev/video0 or libcamera:0")->required();
    cap->add_option("--out", o->out, "PNG file to write")->required();
    cap->add_option("--width", o->width_px, "Width in px (default: the device's)");
    cap->add_option("--height", o->height_px, "Height in px (default: the device's)");
    cap->add_option("--format", o->format, "Pixel format: mono8, mono16 or rgb")
        ->check(CLI::IsMember({"mono8", "mono16", "rgb"}));
    cap->add_option("--exposure-us", o->exposure_us, "Manual exposure in us");
    cap->add_option("--gain", o->gain, "Analogue gain (libcamera: multiplier; v4l2: driver units)");
    cap->add_option("--frames", o->frames, "Frames to capture (the last is written)")
        ->check(CLI::Range(1, 100000));
    cap->add_option("--timeout-ms", o->timeout_ms, "Longest wait for one frame")
        ->check(CLI::Range(1, 600000));
    cap->callback([o] { run_capture(*o); });
}

}  // namespace emask::hw
