#include "performance_writer.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "face_landmarks.hpp"
#include "scene.hpp"
#include "subject.hpp"

namespace emask::sim::tools {

namespace {

using drivers::Status;
using drivers::StatusCode;
namespace fs = std::filesystem;

std::string numbered(const char* prefix, int frame) {
    char name[48];
    std::snprintf(name, sizeof name, "%s_%05d.png", prefix, frame);
    return name;
}

Status write_png(const fs::path& path, const cv::Mat& image) {
    bool ok = false;
    try {
        ok = cv::imwrite(path.string(), image);
    } catch (const cv::Exception&) {
        ok = false;
    }
    return ok ? Status::ok() : Status{StatusCode::kIo, "cannot write " + path.string()};
}

std::string landmarks_toml(const render::Subject& subject, const LandmarkSearch& search,
                           const std::vector<render::Vec3>& posed, const CameraModel& camera,
                           const std::string& performance, double start_s) {
    std::ostringstream out;
    out.precision(10);
    out << "# Facial landmarks of the simulated subject for the warp map's automatic layout.\n"
        << "# image_px: where the feature is in frame 0 (performance '" << performance << "' at " << start_s
        << " s), pixels, (0,0) = centre of the top-left pixel.\n"
        << "# model: [theta_deg, y_mm] on the head model written by emask-sim-head (theta in (-180, 180]).\n"
        << "# Written by emask-sim-performance from the subject's geometry (docs/host-simtools.md).\n"
        << "[layout]\n";
    for (const auto& missing : search.missing) {
        out << "# not found on this subject: " << missing << "\n";
    }
    for (const auto& landmark : search.found) {
        const ImagePoint image = project(camera, posed[landmark.vertex]);
        const CylinderPoint model = to_cylinder(subject.neutral_mm[landmark.vertex]);
        out << "\n[[layout.landmark]]\n"
            << "name = \"" << landmark.name << "\"\n"
            << "image_px = [" << image.x_px << ", " << image.y_px << "]\n"
            << "model = [" << model.theta_deg << ", " << model.y_mm << "]\n";
    }
    return out.str();
}

}  // namespace

CameraModel appliance_camera() {
    CameraModel c;
    c.width_px = 1456;
    c.height_px = 1088;
    c.distance_mm = 1000.0;
    c.focal_px = 3.4 * c.distance_mm;
    c.cx_px = 727.5;
    c.cy_px = 543.5;
    return c;
}

drivers::Expected<PerformanceSummary> write_performance(const PerformanceOptions& options) {
    const bool timed = !options.times.empty();
    const int frame_count = timed ? static_cast<int>(options.times.size()) : options.frames;
    if (frame_count < 1 || frame_count > 1000000) {
        return Status{StatusCode::kInvalidArgument,
                      "frames " + std::to_string(frame_count) + " out of range 1..1000000"};
    }
    if (!(options.fps > 0) || !std::isfinite(options.fps) || !std::isfinite(options.start_s)) {
        return Status{StatusCode::kInvalidArgument, "fps must be positive and start_s finite"};
    }
    auto loaded = render::subject_for(options.subject.data_dir, options.subject.performance);
    if (!loaded) {
        return loaded.status();
    }
    const render::Subject subject = *loaded;  // a copy: the renderer takes its own
    render::SceneRenderer renderer(options.camera, std::move(*loaded), render::SceneParams{},
                                   render::SensorParams{});
    const fs::path dir(options.out_dir);
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (options.photo) {
        fs::create_directories(dir / "photo", ec);
    }
    if (ec) {
        return Status{StatusCode::kIo, "cannot create " + options.out_dir + ": " + ec.message()};
    }
    std::ofstream truth_csv(dir / "truth.csv");
    std::ofstream init_csv(dir / "init.csv");
    if (!truth_csv || !init_csv) {
        return Status{StatusCode::kIo, "cannot write truth.csv / init.csv in " + options.out_dir};
    }
    truth_csv.precision(10);
    init_csv.precision(10);
    truth_csv << "frame,id,x,y,visible\n";
    init_csv << "id,x,y\n";

    const CameraModel& cam = options.camera;
    cv::Mat mono(static_cast<int>(cam.height_px), static_cast<int>(cam.width_px), CV_8UC1);
    cv::Mat rgb(static_cast<int>(cam.height_px), static_cast<int>(cam.width_px), CV_8UC3);
    cv::Mat bgr;
    FrameTruth truth;
    PerformanceSummary summary;
    const std::string performance =
        options.subject.performance.empty() ? render::kDefaultPerformance : options.subject.performance;
    for (int f = 0; f < frame_count; ++f) {
        RenderInput in;
        in.scene = SceneKind::kTracking;
        in.format = RenderFormat::kMono8;
        in.performance_time_s = options.start_s + f / options.fps;
        if (timed) {
            in.performance_time_s = options.times[static_cast<std::size_t>(f)].performance_time_s;
            in.turntable_angle_rad = options.times[static_cast<std::size_t>(f)].turntable_angle_rad;
        }
        in.analogue_gain = options.analogue_gain;
        in.mid_exposure_us = static_cast<drivers::MonotonicUs>(std::llround(in.performance_time_s * 1e6));
        in.exposure_us = options.exposure_us;
        in.coax_light = 1.0;
        in.noise_seed = static_cast<std::uint64_t>(f) + 1;
        renderer.render(in, mono.data, mono.step, &truth);
        if (auto st = write_png(dir / numbered("frame", f), mono); !st) {
            return st;
        }
        for (const auto& d : truth.dots) {
            truth_csv << f << ',' << d.id << ',' << d.x_px << ',' << d.y_px << ',' << (d.visible ? 1 : 0)
                      << '\n';
            if (f == 0 && d.visible) {
                init_csv << d.id << ',' << d.x_px << ',' << d.y_px << '\n';
                ++summary.seeds;
            }
        }
        if (f == 0) {
            // The landmarks where frame 0 shows them: its pose, before the
            // photo render below changes nothing but lights.
            const LandmarkSearch search = find_face_landmarks(subject);
            const auto posed = posed_vertices(subject, renderer.shape_weights());
            std::ofstream toml(dir / "landmarks.toml");
            toml << landmarks_toml(subject, search, posed, cam, performance, options.start_s);
            if (!toml) {
                return Status{StatusCode::kIo, "cannot write " + (dir / "landmarks.toml").string()};
            }
            summary.landmarks = search.found.size();
            summary.missing_landmarks = search.missing;
        }
        if (options.photo) {
            in.format = RenderFormat::kRgb888;
            in.exposure_us = options.photo_exposure_us;
            in.photo_light = 1.0;
            renderer.render(in, rgb.data, rgb.step, nullptr);
            cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
            if (auto st = write_png(dir / "photo" / numbered("photo", f), bgr); !st) {
                return st;
            }
        }
    }
    truth_csv.flush();
    if (!truth_csv || !init_csv.flush()) {
        return Status{StatusCode::kIo, "cannot write truth.csv / init.csv in " + options.out_dir};
    }
    summary.frames = frame_count;
    return summary;
}

drivers::Expected<std::vector<FrameTime>> read_frame_times(const std::string& path) {
    std::ifstream in(path);
    if (!in) {
        return Status{StatusCode::kNotFound, "cannot read the times file " + path};
    }
    const auto split = [](const std::string& line) {
        std::vector<std::string> fields;
        std::stringstream ss(line);
        for (std::string field; std::getline(ss, field, ',');) {
            if (!field.empty() && field.back() == '\r') {
                field.pop_back();
            }
            fields.push_back(field);
        }
        return fields;
    };
    std::string line;
    if (!std::getline(in, line)) {
        return Status{StatusCode::kInvalidArgument, path + ": empty, expected a header"};
    }
    const std::vector<std::string> header = split(line);
    int time_col = -1;
    int angle_col = -1;
    for (std::size_t i = 0; i < header.size(); ++i) {
        if (header[i] == "performance_time_s") {
            time_col = static_cast<int>(i);
        } else if (header[i] == "angle_rad") {
            angle_col = static_cast<int>(i);
        }
    }
    if (time_col < 0) {
        return Status{StatusCode::kInvalidArgument, path + ": the header has no column performance_time_s"};
    }
    std::vector<FrameTime> times;
    for (int line_no = 2; std::getline(in, line); ++line_no) {
        if (line.empty() || line == "\r") {
            continue;
        }
        const std::vector<std::string> f = split(line);
        FrameTime t;
        try {
            std::size_t used = 0;
            const auto number = [&](int col) {
                if (col >= static_cast<int>(f.size())) {
                    throw std::invalid_argument("missing field");
                }
                const std::string& s = f[static_cast<std::size_t>(col)];
                const double v = std::stod(s, &used);
                if (used != s.size() || !std::isfinite(v)) {
                    throw std::invalid_argument("not a number");
                }
                return v;
            };
            t.performance_time_s = number(time_col);
            if (angle_col >= 0) {
                t.turntable_angle_rad = number(angle_col);
            }
        } catch (const std::exception&) {
            return Status{StatusCode::kInvalidArgument,
                          path + " line " + std::to_string(line_no) +
                              ": performance_time_s and angle_rad must be finite numbers"};
        }
        if (t.performance_time_s < 0) {
            return Status{StatusCode::kInvalidArgument,
                          path + " line " + std::to_string(line_no) + ": performance_time_s must be >= 0"};
        }
        times.push_back(t);
    }
    if (times.empty()) {
        return Status{StatusCode::kInvalidArgument, path + ": no frames"};
    }
    return times;
}

}  // namespace emask::sim::tools
