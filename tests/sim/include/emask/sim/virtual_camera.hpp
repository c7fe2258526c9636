// The virtual camera: a simulated global-shutter sensor behind a simcam
// socket (docs/sim/camera.md). The firmware's unmodified simcam:PATH backend
// configures it, maps its memfd buffers read-only and streams from it.
//
// Per frame k after Start (t0 = start time + one frame duration):
//   exposure   [t0 + k·D, t0 + k·D + E)      D frame duration, E exposure
//   mid        t0 + k·D + E/2                  (integer µs; what the truth says)
//   readout    [.. + E, .. + E + R)            R = height × line time
//   ready      t0 + k·D + E + R                the FrameReady is sent then
// At each frame the camera samples the world at mid-exposure (turntable angle,
// light energy per channel over the exposure), asks the renderer to draw
// into a free shared buffer and sends FrameReady. Every frame (delivered or
// not) gets a truth line in truth_dir/frames.jsonl.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "emask/drivers/status.hpp"
#include "emask/sim/render.hpp"
#include "emask/sim/world.hpp"

namespace emask::sim {

// The sensor model. Defaults: the Raspberry Pi Global Shutter camera (Sony
// IMX296, 3.45 µm pixels). Smaller sizes are a centred crop of the sensor
// (the optics stay; the principal point moves with the crop).
struct SimSensorModel {
    std::string name = "imx296";
    std::uint32_t max_width_px = 1456;
    std::uint32_t max_height_px = 1088;
    std::uint32_t min_width_px = 64;
    std::uint32_t min_height_px = 64;
    std::uint32_t width_step_px = 8;  // sizes are rounded down to these steps
    std::uint32_t height_step_px = 2;
    std::uint32_t line_time_ns = 14800;     // readout per row: 1088 rows -> 16.1 ms
    std::uint32_t frame_blanking_us = 500;  // minimum frame duration = readout + this
    std::uint32_t max_frame_duration_us = 1'000'000;
    std::uint32_t default_frame_duration_us = 16'667;  // 60 fps where the size allows
    std::uint32_t min_exposure_us = 30;
    std::uint32_t default_exposure_us = 10'000;  // clamped to the frame duration
    std::uint32_t min_gain_milli = 1000;         // analogue gain 1.0 .. 16.0
    std::uint32_t max_gain_milli = 16000;
    std::uint32_t stride_align_bytes = 64;  // row pitch alignment, like an ISP's output
    std::uint32_t min_buffers = 2;
    std::uint32_t max_buffers = 16;
    // Optics for the renderer's CameraModel.
    double focal_px = 1739.1;  // 6 mm lens / 3.45 µm pixels
    double distance_mm = 1000.0;
};

enum class SceneChoice : std::uint8_t {
    kScan,      // always the scan scene
    kTracking,  // always the tracking scene
    kAuto,      // tracking when the coax light gives more than the photo light in this exposure, else scan
};

using RendererFactory = std::function<drivers::Expected<std::unique_ptr<Renderer>>(const CameraModel&)>;

struct VirtualCameraOptions {
    std::string socket_path;  // where the simcam socket listens (created; removed on exit)
    SimSensorModel sensor;
    SceneChoice scene = SceneChoice::kAuto;
    // Called at every Configure with the configured size; required. The lead
    // passes a wrapper around make_renderer(camera, subject).
    RendererFactory make_renderer;
    // Folder for frames.jsonl (created); empty: no truth file.
    std::string truth_dir;
    std::size_t truth_queue_frames =
        256;                           // frames waiting for the truth writer; more are counted, not written
    std::size_t truth_max_dots = 512;  // dots kept per truth line; more are counted as truncated
};

struct VirtualCameraStats {
    std::uint64_t frames_made = 0;        // exposures the sensor started (sequence numbers used)
    std::uint64_t frames_sent = 0;        // FrameReady records sent
    std::uint64_t dropped_fault = 0;      // camera.drop
    std::uint64_t dropped_no_buffer = 0;  // the client held every buffer
    std::uint64_t dropped_late = 0;       // the simulator fell more than a frame behind real time
    std::uint64_t stalled_frames = 0;     // exposure slots skipped by camera.stall (no sequence used)
    std::uint64_t truth_lines = 0;        // lines written to frames.jsonl
    std::uint64_t truth_overflows = 0;    // truth lines lost because the writer queue was full
    std::uint64_t clients = 0;            // connections accepted
    std::uint64_t protocol_errors = 0;    // malformed or refused requests
};

class VirtualCamera {
public:
    // Listens at options.socket_path and starts the server and truth-writer
    // threads. Errors: kInvalidArgument (no renderer factory; bad sensor
    // model), the listener's errors (naming the path), kIo (truth file).
    static drivers::Expected<std::unique_ptr<VirtualCamera>> start(World& world,
                                                                   const VirtualCameraOptions& options);
    ~VirtualCamera();  // stops and joins, flushes the truth file, removes the socket
    VirtualCamera(const VirtualCamera&) = delete;
    VirtualCamera& operator=(const VirtualCamera&) = delete;

    // {"camera", socket path}, and {"camera.truth", frames.jsonl} when written.
    std::vector<std::pair<std::string, std::string>> endpoints() const;
    VirtualCameraStats stats() const;
    // Waits (at most timeout_ms) until every queued truth line is written and
    // flushed. False on timeout.
    bool flush_truth(int timeout_ms) const;

    class Impl;

private:
    explicit VirtualCamera(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace emask::sim
