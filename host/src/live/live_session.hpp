// The device-driven producer of `emask track --live` and `emask view --live`:
// it connects to the appliance, starts tracking, and on its own thread reads
// every report (DeviceClient::pump_one), warps each complete CentroidFrame
// as it arrives (warp_stage.hpp) and hands the frame to a recorder thread
// (live_recorder.hpp: tracks.csv, latency.csv, warp.glb, warped PNGs). At the
// end it sends stop, pulls the device's own session into OUT/session/ and
// writes OUT/live-summary.json (live_summary.hpp).
//
// For the viewer (`emask view --live`):
//
//   auto session = LiveSession::start(options);      // connects, starts tracking
//   if (!session) { error: session.status(), exit code exit_code_of(...) }
//   LiveFeed& feed = **session;                      // latest(), texture(), ...
//   ... draw loop: feed.latest(snapshot); feed.presented(seq, now_us) ...
//   (*session)->stop();                              // the window was closed
//   LiveOutcome outcome = (*session)->wait();        // stop sent, session pulled
//
// set_recording(false) pauses the host-side recording (tracks.csv rows,
// latency rows, PNGs, glb frames); the device records every frame anyway.
// Nothing on the live thread allocates per frame after the neutral frame
// (the recorder's queue has fixed slots; a full queue is counted, never
// waited for).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "emask/drivers/status.hpp"
#include "live/live_feed.hpp"
#include "model/head_model.hpp"
#include "warp/map_file.hpp"

namespace emask::host::live {

struct LiveOptions {
    std::string device_url;  // already resolved (device::resolve_device)
    std::chrono::milliseconds connect_timeout{3000};
    std::string model_path;
    std::string texture_path;  // "" = the model's texture
    std::string map_path;
    std::string out_dir;
    double duration_s = 0;  // 0 = until stop(), SIGINT or the device ends tracking
    int rate_hz = 60;
    std::uint32_t exposure_us = 2000;
    int auto_count = 64;  // seed mode auto: at most this many spots
    // Non-empty: seed mode listed with these seeds (the CSV `emask track
    // --init` reads, io/seed_csv.hpp: the caller reads it, so this library
    // does not depend on the CLI's); seeds_name and seed_lines for messages.
    struct Seed {
        std::uint32_t id = 0;
        double x_px = 0;
        double y_px = 0;
    };
    std::vector<Seed> seeds;
    std::vector<int> seed_lines;
    std::string seeds_name;
    double spot_size_px = 4;
    int save_every = 0;  // > 0: OUT/warped/frame_NNNNN.png every K-th warped frame
    bool recording = true;
    // How long without any report (Status comes at ~20 Hz) before the link
    // counts as lost for good (an unplug shorter than this is survived).
    std::chrono::milliseconds link_lost_after{10000};
    // Progress lines ("emask track: ...") to stderr.
    bool verbose = true;
    // > 0: the receive-and-warp thread runs SCHED_FIFO at this priority
    // (1..99), so that a busy host does not delay the warp behind other
    // work; refused (no CAP_SYS_NICE or rtprio limit), it says so and runs on.
    int realtime_priority = 0;
};

struct LiveOutcome {
    int exit_code = 0;       // 0 ok, 1 link/I-O, 2 bad input, 3 refused, 4 session incomplete
    std::string message;     // one line when exit_code != 0 (also the end reason)
    std::string end_reason;  // "duration", "stopped", "device left tracking (STATE)", "link lost", ...
    std::string summary_path;
};

// 2 for kInvalidArgument (bad arguments or input files), 3 for kBadState
// (the device refused: its reply named), 1 for everything else.
int exit_code_of(const drivers::Status& status);

class LiveSession : public LiveFeed {
public:
    // Reads the model, map and seeds, creates OUT, connects, checks the
    // device is idle, sends set-spots (listed seeds) and start-tracking, and
    // starts the live thread. Errors: kInvalidArgument naming the file or
    // option; kBadState "... refused: ..." (not idle, fault-active,
    // bad-argument: the device's answer); the connect errors (kNotFound,
    // kPermission, kTimeout, ...).
    static drivers::Expected<std::unique_ptr<LiveSession>> start(const LiveOptions& options);
    ~LiveSession() override;  // stop() and wait()

    // Blocks until the live thread has ended, stop was sent, the session was
    // pulled and the summary written (once; later calls return the same).
    LiveOutcome wait();

    // LiveFeed.
    const cv::Mat& texture() const override;
    bool latest(FeedSnapshot& out) override;
    void set_recording(bool on) override;
    void presented(std::uint32_t frame_seq, std::int64_t presented_us) override;
    bool running() const override;
    std::string error() const override;
    void stop() override;  // safe from a signal handler's helper thread, any thread

    struct Impl;

private:
    explicit LiveSession(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace emask::host::live
