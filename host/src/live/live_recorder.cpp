#include "live/live_recorder.hpp"

#include <chrono>
#include <filesystem>
#include <system_error>
#include <utility>

#include <opencv2/imgcodecs.hpp>

namespace emask::host::live {

namespace {

const char* state_name(render::TrackState s) noexcept {
    switch (s) {
        case render::TrackState::kTracked: return "tracked";
        case render::TrackState::kLost: return "lost";
        case render::TrackState::kReacquired: return "reacquired";
    }
    return "lost";
}

std::string png_path(const std::string& dir, int frame) {
    char name[64];
    std::snprintf(name, sizeof name, "frame_%05d.png", frame);
    return (std::filesystem::path(dir) / "warped" / name).string();
}

}  // namespace

drivers::Expected<std::unique_ptr<LiveRecorder>> LiveRecorder::open(const std::string& out_dir,
                                                                    std::size_t slots,
                                                                    std::size_t spots_capacity) {
    using drivers::Status;
    using drivers::StatusCode;
    std::unique_ptr<LiveRecorder> r(new LiveRecorder());
    r->out_dir_ = out_dir;
    const std::string tracks = (std::filesystem::path(out_dir) / "tracks.csv").string();
    const std::string latency = (std::filesystem::path(out_dir) / "latency.csv").string();
    r->tracks_ = std::fopen(tracks.c_str(), "w");
    if (!r->tracks_) return Status(StatusCode::kIo, "cannot create '" + tracks + "'");
    r->latency_ = std::fopen(latency.c_str(), "w");
    if (!r->latency_) return Status(StatusCode::kIo, "cannot create '" + latency + "'");
    std::fprintf(r->tracks_, "frame,id,x,y,state,intensity\n");
    std::fprintf(r->latency_, "frame_seq,mid_exposure_us,received_us,warped_us\n");
    r->slots_.resize(std::max<std::size_t>(slots, 2));
    for (FrameRecord& f : r->slots_) f.spots.reserve(spots_capacity);
    r->record_thread_ = std::thread([p = r.get()] { p->record_loop(); });
    r->mesh_thread_ = std::thread([p = r.get()] { p->mesh_loop(); });
    return r;
}

LiveRecorder::~LiveRecorder() {
    if (record_thread_.joinable() || mesh_thread_.joinable()) (void)finish();
    if (tracks_) std::fclose(tracks_);
    if (latency_) std::fclose(latency_);
}

FrameRecord* LiveRecorder::claim() noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    if (head - tail >= slots_.size()) {
        frames_dropped_.fetch_add(1, std::memory_order_relaxed);
        return nullptr;
    }
    FrameRecord& r = slots_[head % slots_.size()];
    r.spots.clear();
    return &r;
}

void LiveRecorder::commit() noexcept { head_.fetch_add(1, std::memory_order_release); }

void LiveRecorder::configure_meshes(const cv::Mat& texture, double glb_fps, int save_every) {
    const std::lock_guard<std::mutex> lock(mesh_mutex_);
    texture_ = texture;
    glb_fps_ = glb_fps;
    save_every_ = save_every;
}

void LiveRecorder::push_mesh(const model::Mesh& mesh, int stream_frame, bool to_glb, bool to_png) {
    if (!to_glb && !to_png) return;
    MeshJob* free_job = nullptr;
    {
        const std::lock_guard<std::mutex> lock(mesh_mutex_);
        for (MeshJob& j : mesh_jobs_)
            if (!j.busy && !j.full) {
                free_job = &j;
                j.busy = true;  // ours while we copy into it
                break;
            }
    }
    if (!free_job) {
        if (to_glb) glb_dropped_.fetch_add(1);
        if (to_png) png_dropped_.fetch_add(1);
        return;
    }
    // The copy reuses the slot's buffers after its first use.
    free_job->mesh.layout = mesh.layout;
    free_job->mesh.position_mm = mesh.position_mm;
    free_job->mesh.normal = mesh.normal;
    free_job->mesh.uv = mesh.uv;
    if (free_job->mesh.triangles.size() != mesh.triangles.size()) free_job->mesh.triangles = mesh.triangles;
    free_job->stream_frame = stream_frame;
    free_job->to_glb = to_glb;
    free_job->to_png = to_png;
    {
        const std::lock_guard<std::mutex> lock(mesh_mutex_);
        free_job->busy = false;
        free_job->full = true;
    }
    mesh_cv_.notify_one();
}

void LiveRecorder::note_error(const std::string& message) {
    const std::lock_guard<std::mutex> lock(error_mutex_);
    if (error_.empty()) error_ = message;
}

void LiveRecorder::write_record(const FrameRecord& r) {
    for (const render::TrackSample& s : r.spots)
        std::fprintf(tracks_, "%d,%u,%.4f,%.4f,%s,%.2f\n", r.stream_frame, static_cast<unsigned>(s.id),
                     s.x_px, s.y_px, state_name(s.state), s.intensity);
    std::fprintf(latency_, "%u,%lld,%lld,%lld\n", static_cast<unsigned>(r.frame_seq),
                 static_cast<long long>(r.mid_exposure_us), static_cast<long long>(r.received_us),
                 static_cast<long long>(r.warped_us));
    latencies_.exposure_to_received_us.push_back(static_cast<double>(r.received_us - r.mid_exposure_us));
    latencies_.exposure_to_warped_us.push_back(static_cast<double>(r.warped_us - r.mid_exposure_us));
    latencies_.received_to_warped_us.push_back(static_cast<double>(r.warped_us - r.received_us));
    frames_recorded_.fetch_add(1, std::memory_order_relaxed);
}

void LiveRecorder::record_loop() {
    for (;;) {
        const std::size_t head = head_.load(std::memory_order_acquire);
        std::size_t tail = tail_.load(std::memory_order_relaxed);
        if (tail == head) {
            // Re-read head after seeing ending_: a commit just before it must not be lost.
            if (ending_ && head_.load(std::memory_order_acquire) == tail) break;
            // Polling keeps the live thread free of any notify (a syscall
            // when we wait); 2 ms of queueing is nothing for a file.
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
            continue;
        }
        while (tail != head) {
            write_record(slots_[tail % slots_.size()]);
            ++tail;
            tail_.store(tail, std::memory_order_release);
        }
    }
}

void LiveRecorder::do_mesh_job(MeshJob& job) {
    if (job.to_glb && !glb_failed_) {
        std::optional<formats::FormatError> e;
        if (!glb_open_) {
            // The first glb mesh is the neutral one: the performance's base.
            e = glb_.open((std::filesystem::path(out_dir_) / "warp.glb").string(), job.mesh, texture_,
                          glb_fps_);
            glb_open_ = !e;
        }
        if (!e) e = glb_.add_frame(job.mesh);
        if (e) {
            glb_failed_ = true;
            note_error(e->message());
        } else {
            glb_frames_.fetch_add(1);
        }
    }
    if (job.to_png) {
        if (!camera_fixed_) {
            // Every PNG uses the first one's camera, so the head neither
            // zooms nor shifts as the face moves (as `emask warp --format png`).
            const render::Camera c = render::Camera::make(job.mesh, view_);
            view_.distance_mm = c.distance_mm;
            view_.fixed_centre = true;
            view_.centre_mm = c.centre_mm;
            camera_fixed_ = true;
            std::error_code ec;
            std::filesystem::create_directories(std::filesystem::path(out_dir_) / "warped", ec);
        }
        const std::string path = png_path(out_dir_, job.stream_frame);
        bool ok = false;
        try {
            ok = cv::imwrite(path, renderer_.render(job.mesh, texture_, view_));
        } catch (const cv::Exception&) {
            ok = false;
        }
        if (ok) {
            png_written_.fetch_add(1);
        } else {
            note_error("cannot write '" + path + "'");
        }
    }
}

void LiveRecorder::mesh_loop() {
    std::unique_lock<std::mutex> lock(mesh_mutex_);
    for (;;) {
        MeshJob* job = nullptr;
        // Oldest first would need a sequence; frames are pushed in order and
        // at most three wait, so the lowest stream frame is the oldest.
        for (MeshJob& j : mesh_jobs_)
            if (j.full && (!job || j.stream_frame < job->stream_frame)) job = &j;
        if (!job) {
            if (ending_) break;
            mesh_cv_.wait_for(lock, std::chrono::milliseconds(50));
            continue;
        }
        job->busy = true;
        job->full = false;
        lock.unlock();
        do_mesh_job(*job);
        lock.lock();
        job->busy = false;
    }
}

drivers::Status LiveRecorder::finish() {
    ending_ = true;
    mesh_cv_.notify_all();
    if (record_thread_.joinable()) record_thread_.join();
    if (mesh_thread_.joinable()) mesh_thread_.join();
    if (tracks_ && std::fclose(tracks_) != 0)
        note_error("cannot finish writing tracks.csv in '" + out_dir_ + "'");
    tracks_ = nullptr;
    if (latency_ && std::fclose(latency_) != 0)
        note_error("cannot finish writing latency.csv in '" + out_dir_ + "'");
    latency_ = nullptr;
    if (glb_open_ && !glb_failed_) {
        if (auto e = glb_.finish()) note_error(e->message());
        glb_open_ = false;
    }
    const std::lock_guard<std::mutex> lock(error_mutex_);
    if (!error_.empty()) return drivers::Status(drivers::StatusCode::kIo, error_);
    return drivers::Status::ok();
}

RecorderCounts LiveRecorder::counts() const {
    RecorderCounts c;
    c.frames_recorded = frames_recorded_.load();
    c.frames_dropped = frames_dropped_.load();
    c.glb_frames = glb_frames_.load();
    c.glb_dropped = glb_dropped_.load();
    c.png_written = png_written_.load();
    c.png_dropped = png_dropped_.load();
    return c;
}

}  // namespace emask::host::live
