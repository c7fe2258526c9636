#include "sim_truth.hpp"

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

namespace emask::firmware::daemon::testing {
namespace {

using drivers::Status;
using drivers::StatusCode;
using nlohmann::json;

Status missing(const std::string& key) {
    return Status(StatusCode::kProtocol, "frames.jsonl: no key '" + key + "'");
}

}  // namespace

drivers::Expected<TruthFrame> parse_truth_frame(const std::string& json_line) {
    const json j = json::parse(json_line, nullptr, false);
    if (j.is_discarded() || !j.is_object())
        return Status(StatusCode::kProtocol, "frames.jsonl: not a JSON object");
    TruthFrame f;
    try {
        for (const char* key : {"seq", "fate", "mid_exposure_us", "reported_mid_exposure_us", "angle_deg"})
            if (!j.contains(key)) return missing(key);
        f.seq = j.at("seq").get<std::uint64_t>();
        f.fate = j.at("fate").get<std::string>();
        f.mid_exposure_us = j.at("mid_exposure_us").get<std::uint64_t>();
        f.reported_mid_exposure_us = j.at("reported_mid_exposure_us").get<std::uint64_t>();
        f.exposure_us = j.value("exposure_us", 0U);
        f.angle_deg = j.at("angle_deg").get<double>();
        f.scene = j.value("scene", std::string());
        f.coax = j.value("coax", 0.0);
        f.photo = j.value("photo", 0.0);
        f.line = j.value("line", 0.0);
        if (j.contains("dots")) {
            for (const json& d : j.at("dots")) {
                TruthDot dot;
                dot.id = d.at("id").get<int>();
                dot.x_px = d.at("x").get<double>();
                dot.y_px = d.at("y").get<double>();
                dot.visible = d.at("visible").get<bool>();
                dot.peak_dn = d.value("peak", 0.0);
                f.dots.push_back(dot);
            }
        }
    } catch (const json::exception& e) {
        return Status(StatusCode::kProtocol, std::string("frames.jsonl: ") + e.what());
    }
    return f;
}

drivers::Expected<std::vector<TruthFrame>> read_truth_frames(const std::string& truth_dir,
                                                             drivers::MonotonicUs from_us) {
    const std::string path = truth_dir + "/frames.jsonl";
    std::ifstream in(path, std::ios::binary);
    if (!in) return Status(StatusCode::kNotFound, "no truth file " + path);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    std::vector<TruthFrame> out;
    std::size_t line_no = 0;
    for (std::size_t at = 0; at < text.size();) {
        const std::size_t nl = text.find('\n', at);
        if (nl == std::string::npos) break;  // being written
        ++line_no;
        const std::string line = text.substr(at, nl - at);
        at = nl + 1;
        if (line.empty()) continue;
        // Cheap pre-filter on the true mid-exposure, so that long runs stay quick.
        if (from_us != 0) {
            const auto key = line.find("\"mid_exposure_us\":");
            if (key != std::string::npos && std::strtoull(line.c_str() + key + 18, nullptr, 10) < from_us)
                continue;
        }
        auto frame = parse_truth_frame(line);
        if (!frame)
            return Status(StatusCode::kProtocol,
                          path + " line " + std::to_string(line_no) + ": " + frame.status().message());
        out.push_back(std::move(*frame));
    }
    return out;
}

drivers::Expected<CylinderTruth> read_cylinder_truth(const std::string& truth_dir) {
    const std::string json_path = truth_dir + "/cylinder.json";
    std::ifstream in(json_path);
    if (!in) return Status(StatusCode::kNotFound, "no truth file " + json_path);
    const json j = json::parse(in, nullptr, false);
    if (j.is_discarded() || !j.is_object())
        return Status(StatusCode::kProtocol, json_path + ": not a JSON object");
    CylinderTruth t;
    try {
        t.columns = j.at("columns").get<std::uint32_t>();
        t.rows = j.at("rows").get<std::uint32_t>();
        t.y_top_mm = j.at("y_top_mm").get<double>();
        t.y_step_mm = j.at("y_step_mm").get<double>();
        t.range_quantum_mm = j.value("range_quantum_mm", 0.01);
    } catch (const json::exception& e) {
        return Status(StatusCode::kProtocol, json_path + ": " + e.what());
    }
    const std::string rgb_path = truth_dir + "/cylinder_rgb.png";
    const cv::Mat bgr = cv::imread(rgb_path, cv::IMREAD_COLOR);
    if (bgr.empty()) return Status(StatusCode::kNotFound, "cannot read " + rgb_path);
    const std::string range_path = truth_dir + "/cylinder_range.png";
    const cv::Mat range = cv::imread(range_path, cv::IMREAD_UNCHANGED);
    if (range.empty()) return Status(StatusCode::kNotFound, "cannot read " + range_path);
    if (range.type() != CV_16UC1) return Status(StatusCode::kProtocol, range_path + " is not 16-bit gray");
    for (const cv::Mat* m : {&bgr, &range})
        if (m->cols != static_cast<int>(t.columns) || m->rows != static_cast<int>(t.rows))
            return Status(StatusCode::kProtocol, truth_dir + ": a cylinder PNG is " +
                                                     std::to_string(m->cols) + "x" + std::to_string(m->rows) +
                                                     ", cylinder.json says " + std::to_string(t.columns) +
                                                     "x" + std::to_string(t.rows));
    t.rgb.resize(std::size_t{t.columns} * t.rows * 3);
    t.radius_mm.resize(std::size_t{t.columns} * t.rows);
    for (std::uint32_t r = 0; r < t.rows; ++r) {
        const auto* src = bgr.ptr<cv::Vec3b>(static_cast<int>(r));
        const auto* units = range.ptr<std::uint16_t>(static_cast<int>(r));
        for (std::uint32_t c = 0; c < t.columns; ++c) {
            std::uint8_t* dst = &t.rgb[(std::size_t{r} * t.columns + c) * 3];
            dst[0] = src[c][2];
            dst[1] = src[c][1];
            dst[2] = src[c][0];
            t.radius_mm[std::size_t{r} * t.columns + c] =
                static_cast<float>(static_cast<double>(units[c]) * t.range_quantum_mm);
        }
    }
    return t;
}

}  // namespace emask::firmware::daemon::testing
