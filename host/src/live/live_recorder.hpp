// The recording side of a live session, off the live thread: a fixed-slot
// single-producer queue of frames (the live thread claims a slot, fills it,
// commits; a full queue is counted, never waited for) drained by a recorder
// thread into OUT/tracks.csv and OUT/latency.csv, and a second small queue
// of mesh copies drained by a mesh thread into OUT/warp.glb (the streaming
// GltfAnimationWriter) and OUT/warped/frame_NNNNN.png (render::Renderer,
// the neutral head's camera).
//
// tracks.csv: `emask track`'s format (render/track_table.hpp); frame = the
// stream frame number (frame_seq − the first frame_seq with spots), so that
// `emask warp --map` with the same map reproduces the live warp (the same
// neutral frame). latency.csv: frame_seq,mid_exposure_us,received_us,
// warped_us (device frame_seq; mid-exposure on the device clock, the rest
// host CLOCK_MONOTONIC).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "emask/drivers/status.hpp"
#include "mesh/export.hpp"
#include "model/mesh.hpp"
#include "render/rasterizer.hpp"
#include "render/track_table.hpp"

namespace emask::host::live {

struct FrameRecord {
    std::uint32_t frame_seq = 0;
    int stream_frame = 0;
    std::int64_t mid_exposure_us = 0;
    std::int64_t received_us = 0;
    std::int64_t warped_us = 0;
    std::vector<render::TrackSample> spots;
};

struct RecorderCounts {
    std::uint64_t frames_recorded = 0;  // rows of latency.csv
    std::uint64_t frames_dropped = 0;   // the queue was full (should stay 0)
    std::uint64_t glb_frames = 0;
    std::uint64_t glb_dropped = 0;  // no free mesh slot
    std::uint64_t png_written = 0;
    std::uint64_t png_dropped = 0;
};

struct RecorderLatencies {
    std::vector<double> exposure_to_received_us;
    std::vector<double> exposure_to_warped_us;
    std::vector<double> received_to_warped_us;
};

class LiveRecorder {
public:
    // Opens OUT/tracks.csv and OUT/latency.csv (headers written) and starts
    // both threads. spots_capacity: spots per slot reserved up front.
    // Errors: kIo naming the file that cannot be created.
    static drivers::Expected<std::unique_ptr<LiveRecorder>> open(const std::string& out_dir,
                                                                 std::size_t slots,
                                                                 std::size_t spots_capacity);
    ~LiveRecorder();

    // Live thread: a free slot to fill (its spots cleared, capacity kept), or
    // null when the queue is full (counted as dropped).
    FrameRecord* claim() noexcept;
    void commit() noexcept;

    // Live thread: the warp.glb (glb_fps, every glb_stride-th warped frame,
    // at most glb_max_frames) and the PNGs (every save_every-th). Call
    // before the first mesh (the neutral one is the glb's base).
    void configure_meshes(const cv::Mat& texture, double glb_fps, int save_every);
    // Live thread: hands a copy of `mesh` (stream frame) to the mesh thread
    // for the glb (to_glb) and/or a PNG (to_png); a busy mesh thread drops it
    // (counted).
    void push_mesh(const model::Mesh& mesh, int stream_frame, bool to_glb, bool to_png);

    // Ends both threads after draining, closes the CSVs and finishes the glb.
    // Errors: kIo for a failed write (the first one).
    drivers::Status finish();

    RecorderCounts counts() const;
    // Valid after finish().
    RecorderLatencies& latencies() noexcept { return latencies_; }

private:
    struct MeshJob {
        model::Mesh mesh;
        int stream_frame = 0;
        bool to_glb = false;
        bool to_png = false;
        bool busy = false;  // owned by the mesh thread
        bool full = false;  // waiting for the mesh thread
    };

    LiveRecorder() = default;
    void record_loop();
    void mesh_loop();
    void write_record(const FrameRecord& r);
    void do_mesh_job(MeshJob& job);
    void note_error(const std::string& message);

    std::string out_dir_;
    std::FILE* tracks_ = nullptr;
    std::FILE* latency_ = nullptr;
    std::vector<FrameRecord> slots_;
    std::atomic<std::size_t> head_{0};  // next slot the live thread fills
    std::atomic<std::size_t> tail_{0};  // next slot the recorder writes
    std::atomic<bool> ending_{false};
    std::atomic<std::uint64_t> frames_dropped_{0};
    std::atomic<std::uint64_t> frames_recorded_{0};
    RecorderLatencies latencies_;

    std::mutex mesh_mutex_;
    std::condition_variable mesh_cv_;
    std::vector<MeshJob> mesh_jobs_ = std::vector<MeshJob>(3);
    cv::Mat texture_;
    double glb_fps_ = 30;
    int save_every_ = 0;
    bool glb_open_ = false;
    bool glb_failed_ = false;
    model::GltfAnimationWriter glb_;
    bool camera_fixed_ = false;
    render::Renderer renderer_;
    render::View view_;
    std::atomic<std::uint64_t> glb_frames_{0}, glb_dropped_{0}, png_written_{0}, png_dropped_{0};

    mutable std::mutex error_mutex_;
    std::string error_;
    std::thread record_thread_;
    std::thread mesh_thread_;
};

}  // namespace emask::host::live
