// `emask slitscan`: the appliance's slit-scan panorama assembler
// (emask_firmware_slitscan, docs/firmware-slitscan.md) run offline on
// recorded frames, so that it can be checked and reused. The same code runs
// in emaskd.
#include <fnmatch.h>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <system_error>
#include <vector>

#include "cli/commands.hpp"
#include "emask/firmware/slitscan.hpp"

namespace emask::host {

namespace {

namespace fs = std::filesystem;

struct SlitscanOptions {
    std::string frames;
    std::string angles;
    int columns = 0;
    double slit_x_px = std::nan("");  // NaN: the image's centre column
    int slit_width_px = 1;
    double margin_deg = 10.0;
    double max_gap_columns = 3.0;
    std::string out;
};

int fail(const std::string& message) {
    std::cerr << "emask slitscan: " << message << "\n";
    return 1;
}

bool has_wildcard(const std::string& s) { return s.find_first_of("*?[") != std::string::npos; }

// The frame files, sorted by name: a pattern with wildcards in the file name
// (expanded here, so quoting is safe), a directory (its .png files) or one
// file. Empty with `error` set when nothing matches.
std::vector<std::string> list_frames(const std::string& spec, std::string& error) {
    std::vector<std::string> files;
    std::error_code ec;
    const fs::path p(spec);
    if (has_wildcard(p.filename().string())) {
        const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
        if (has_wildcard(dir.string())) {
            error = "--frames: wildcards are only supported in the file name: '" + spec + "'";
            return {};
        }
        const std::string pattern = p.filename().string();
        for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
            if (!it->is_regular_file(ec)) continue;
            if (fnmatch(pattern.c_str(), it->path().filename().string().c_str(), 0) == 0)
                files.push_back(it->path().string());
        }
    } else if (fs::is_directory(p, ec)) {
        for (fs::directory_iterator it(p, ec), end; !ec && it != end; it.increment(ec))
            if (it->is_regular_file(ec) && it->path().extension() == ".png")
                files.push_back(it->path().string());
    } else if (fs::is_regular_file(p, ec)) {
        files.push_back(spec);
    }
    if (files.empty()) error = "--frames: no frames match '" + spec + "'";
    std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) {
        return fs::path(a).filename() < fs::path(b).filename();
    });
    return files;
}

// angles.csv: header exactly `frame,angle_deg`, then one row per frame in
// sorted file order. `frame` is the row's 0-based index or the frame's file
// name; angle_deg is the unwrapped turntable angle at mid-exposure.
bool read_angles(const std::string& path, const std::vector<std::string>& files, std::vector<double>& angles,
                 std::string& error) {
    std::ifstream in(path);
    if (!in) {
        error = "cannot read the angles file '" + path + "'";
        return false;
    }
    std::string line;
    int line_no = 0;
    const auto strip = [](std::string& s) {
        if (!s.empty() && s.back() == '\r') s.pop_back();
    };
    if (!std::getline(in, line)) {
        error = path + ": empty file (expected the header 'frame,angle_deg')";
        return false;
    }
    ++line_no;
    strip(line);
    if (line != "frame,angle_deg") {
        error = path + " line 1: header is '" + line + "', expected exactly 'frame,angle_deg'";
        return false;
    }
    while (std::getline(in, line)) {
        ++line_no;
        strip(line);
        const std::string where = path + " line " + std::to_string(line_no) + ": ";
        if (line.empty()) {
            error = where + "empty line";
            return false;
        }
        const std::size_t comma = line.find(',');
        if (comma == std::string::npos || line.find(',', comma + 1) != std::string::npos) {
            error = where + "expected two fields 'frame,angle_deg', got '" + line + "'";
            return false;
        }
        const std::string frame = line.substr(0, comma);
        const std::string value = line.substr(comma + 1);
        const std::size_t row = angles.size();
        if (row >= files.size()) {
            error = where + "more rows than the " + std::to_string(files.size()) + " frames of --frames";
            return false;
        }
        const std::string name = fs::path(files[row]).filename().string();
        if (frame != std::to_string(row) && frame != name) {
            error = where + "frame '" + frame + "' is not row " + std::to_string(row) + " ('" + name +
                    "' in sorted file order)";
            return false;
        }
        double angle = 0;
        const char* end = value.data() + value.size();
        const auto [ptr, ec] = std::from_chars(value.data(), end, angle);
        if (value.empty() || ec != std::errc() || ptr != end || !std::isfinite(angle)) {
            error = where + "angle_deg '" + value + "' is not a finite number";
            return false;
        }
        angles.push_back(angle);
    }
    if (angles.size() != files.size()) {
        error = path + ": " + std::to_string(angles.size()) + " angle rows but " +
                std::to_string(files.size()) + " frames match --frames";
        return false;
    }
    return true;
}

// Decodes one frame as 8-bit mono or RGB (OpenCV's BGR order is swapped).
bool read_frame(const std::string& path, cv::Mat& out, std::string& error) {
    cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (m.empty()) {
        error = "cannot read image '" + path + "'";
        return false;
    }
    if (m.depth() != CV_8U) {
        error = "'" + path + "' is not 8-bit (slitscan takes 8-bit mono or RGB frames)";
        return false;
    }
    if (m.channels() == 3) {
        cv::cvtColor(m, out, cv::COLOR_BGR2RGB);
    } else if (m.channels() == 4) {
        cv::cvtColor(m, out, cv::COLOR_BGRA2RGB);
    } else if (m.channels() == 1) {
        out = m;
    } else {
        error = "'" + path + "' has " + std::to_string(m.channels()) + " channels (expected mono or colour)";
        return false;
    }
    return true;
}

std::string mask_path_for(const std::string& out) {
    const fs::path p(out);
    return (p.parent_path() / (p.stem().string() + "_mask" + p.extension().string())).string();
}

int run_slitscan(const SlitscanOptions& o) {
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    if (o.frames.empty()) return fail("--frames is required (a quoted glob such as 'dir/*.png')");
    if (o.angles.empty()) return fail("--angles is required (a CSV with header frame,angle_deg)");
    if (o.out.empty()) return fail("--out is required (the panorama PNG to write)");
    if (o.columns < 2 || o.columns > 65536)
        return fail("--columns N needs 2 <= N <= 65536, got " + std::to_string(o.columns));
    if (o.slit_width_px < 1 || o.slit_width_px > 64)
        return fail("--slit-width needs 1..64 px, got " + std::to_string(o.slit_width_px));
    if (!(o.margin_deg >= 0 && o.margin_deg <= 360))
        return fail("--margin-deg needs 0..360, got " + std::to_string(o.margin_deg));
    if (!(o.max_gap_columns > 0) || !std::isfinite(o.max_gap_columns))
        return fail("--max-gap needs a positive number of columns, got " + std::to_string(o.max_gap_columns));

    std::string error;
    const std::vector<std::string> files = list_frames(o.frames, error);
    if (files.empty()) return fail(error);
    std::vector<double> angles;
    if (!read_angles(o.angles, files, angles, error)) return fail(error);

    cv::Mat frame;
    if (!read_frame(files[0], frame, error)) return fail(error);
    firmware::PanoramaGeometry g;
    g.columns_per_turn = static_cast<std::uint32_t>(o.columns);
    g.width_px = static_cast<std::uint32_t>(frame.cols);
    g.rows = static_cast<std::uint32_t>(frame.rows);
    g.format = frame.channels() == 3 ? firmware::SlitPixelFormat::kRgb888 : firmware::SlitPixelFormat::kMono8;
    g.slit_x_px = std::isnan(o.slit_x_px) ? (frame.cols - 1) / 2.0 : o.slit_x_px;
    g.slit_width_px = static_cast<std::uint32_t>(o.slit_width_px);
    g.margin_deg = o.margin_deg;
    g.max_gap_columns = o.max_gap_columns;
    const double half = 0.5 * (o.slit_width_px - 1);
    if (!std::isfinite(g.slit_x_px) || g.slit_x_px - half < 0 || g.slit_x_px + half > frame.cols - 1.0) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%g", g.slit_x_px);
        return fail(std::string("--slit-x ") + buf + " (band " + std::to_string(o.slit_width_px) +
                    " px) is outside the columns 0.." + std::to_string(frame.cols - 1) + " of '" + files[0] +
                    "'");
    }
    if (const std::string why = firmware::check_geometry(g); !why.empty()) return fail(why);

    firmware::SlitScanAssembler assembler(g);
    for (std::size_t i = 0; i < files.size(); ++i) {
        if (i > 0 && !read_frame(files[i], frame, error)) return fail(error);
        const firmware::SlitFrameView view{
            frame.ptr<std::uint8_t>(0), static_cast<std::uint32_t>(frame.cols),
            static_cast<std::uint32_t>(frame.rows), frame.step[0],
            frame.channels() == 3 ? firmware::SlitPixelFormat::kRgb888 : firmware::SlitPixelFormat::kMono8};
        const firmware::SlitScanError e = assembler.add_slit(view, angles[i]);
        if (e == firmware::SlitScanError::kSizeMismatch)
            return fail("frame '" + files[i] + "' is " + std::to_string(frame.cols) + "x" +
                        std::to_string(frame.rows) + " but the first frame '" + files[0] + "' is " +
                        std::to_string(g.width_px) + "x" + std::to_string(g.rows));
        if (e == firmware::SlitScanError::kFormatMismatch)
            return fail("frame '" + files[i] + "' is " + (frame.channels() == 3 ? "colour" : "mono") +
                        " but the first frame '" + files[0] + "' is not");
        if (e != firmware::SlitScanError::kNone)
            return fail("frame '" + files[i] + "': " + firmware::to_string(e));
    }
    const firmware::PanoramaResult r = assembler.finish();

    cv::Mat pano(static_cast<int>(r.rows), static_cast<int>(r.columns), r.channels == 3 ? CV_8UC3 : CV_8UC1,
                 const_cast<std::uint8_t*>(r.pixels.data()));
    cv::Mat to_write;
    if (r.channels == 3) {
        cv::cvtColor(pano, to_write, cv::COLOR_RGB2BGR);
    } else {
        to_write = pano;
    }
    try {
        if (!cv::imwrite(o.out, to_write)) return fail("cannot write '" + o.out + "'");
    } catch (const cv::Exception&) {
        return fail("cannot write '" + o.out + "' (unknown image extension?)");
    }
    cv::Mat mask(static_cast<int>(r.rows), static_cast<int>(r.columns), CV_8UC1);
    for (int y = 0; y < mask.rows; ++y)
        std::copy(r.column_mask.begin(), r.column_mask.end(), mask.ptr<std::uint8_t>(y));
    const std::string mask_path = mask_path_for(o.out);
    try {
        if (!cv::imwrite(mask_path, mask)) return fail("cannot write '" + mask_path + "'");
    } catch (const cv::Exception&) {
        return fail("cannot write '" + mask_path + "'");
    }

    const firmware::SlitScanStats& s = r.stats;
    std::printf("panorama %ux%u %s -> %s (mask %s)\n", r.columns, r.rows, r.channels == 3 ? "rgb" : "mono",
                o.out.c_str(), mask_path.c_str());
    std::printf("columns_filled=%u columns_void=%u columns_blended=%u\n", s.columns_filled, s.columns_void,
                s.columns_blended);
    std::printf("frames=%zu used=%llu not_advancing=%llu past_end=%llu gaps_not_bridged=%llu\n", files.size(),
                static_cast<unsigned long long>(s.frames_used),
                static_cast<unsigned long long>(s.frames_not_advancing),
                static_cast<unsigned long long>(s.frames_past_end),
                static_cast<unsigned long long>(s.gaps_not_bridged));
    std::printf("direction=%s start_deg=%.4f travel_deg=%.4f max_step_deg=%.4f slit_x_px=%.3f\n",
                firmware::to_string(s.direction), s.start_angle_deg, s.travel_deg, s.max_step_deg,
                g.slit_x_px);
    return 0;
}

}  // namespace

void add_slitscan_command(CLI::App& app) {
    auto opts = std::make_shared<SlitscanOptions>();
    auto* cmd =
        app.add_subcommand("slitscan", "Assemble a peripheral (slit-scan) panorama from recorded frames");
    cmd->add_option("--frames", opts->frames, "Frames: a quoted glob ('dir/*.png', sorted by name)");
    cmd->add_option("--angles", opts->angles, "CSV, header frame,angle_deg: turntable angle at mid-exposure");
    cmd->add_option("--columns", opts->columns, "Panorama columns per turn (column k = angle k*360/N)");
    cmd->add_option("--slit-x", opts->slit_x_px, "Image column of the axis, sub-pixel (default: the centre)");
    cmd->add_option("--slit-width", opts->slit_width_px, "Columns averaged around --slit-x (default 1)");
    cmd->add_option("--margin-deg", opts->margin_deg,
                    "Capture past 360 deg that is cross-faded (default 10)");
    cmd->add_option("--max-gap", opts->max_gap_columns,
                    "Widest step between frames that is interpolated, in columns (default 3)");
    cmd->add_option("--out", opts->out, "Panorama PNG; the void mask goes to <out>_mask.png");
    cmd->callback([opts] {
        int rc = 1;
        try {
            rc = run_slitscan(*opts);
        } catch (const std::exception& e) {
            rc = fail(e.what());
        }
        if (rc != 0) throw CLI::RuntimeError(rc);
    });
}

}  // namespace emask::host
