#include "io/frames.hpp"

#include <fnmatch.h>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <system_error>

namespace emask::host {

namespace fs = std::filesystem;

namespace {

bool has_wildcard(const std::string& s) { return s.find_first_of("*?[") != std::string::npos; }

bool is_image_name(const fs::path& p) {
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    return ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".pgm" || ext == ".bmp" ||
           ext == ".jpg" || ext == ".jpeg";
}

}  // namespace

FrameReader::FrameReader(const std::string& spec) {
    std::error_code ec;
    const fs::path p(spec);
    if (has_wildcard(p.filename().string())) {
        const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
        if (has_wildcard(dir.string())) {
            error_ = "wildcards are only supported in the file name: '" + spec + "'";
            return;
        }
        const std::string pattern = p.filename().string();
        if (!fs::is_directory(dir, ec)) {
            error_ = "no frames match '" + spec + "' (no directory '" + dir.string() + "')";
            return;
        }
        for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
            if (!it->is_regular_file(ec)) continue;
            const std::string fname = it->path().filename().string();
            if (fnmatch(pattern.c_str(), fname.c_str(), 0) == 0) files_.push_back(it->path().string());
        }
        if (ec) {
            error_ = "cannot list '" + dir.string() + "': " + ec.message();
            return;
        }
        if (files_.empty()) error_ = "no frames match '" + spec + "'";
    } else if (fs::is_directory(p, ec)) {
        for (fs::directory_iterator it(p, ec), end; !ec && it != end; it.increment(ec))
            if (it->is_regular_file(ec) && it->path().extension() == ".png")
                files_.push_back(it->path().string());
        if (files_.empty()) error_ = "no .png frames in directory '" + spec + "'";
    } else if (!fs::exists(p, ec)) {
        error_ = "no frames match '" + spec + "'";
    } else if (is_image_name(p)) {
        files_.push_back(spec);
    } else {
        // Files only go to FFmpeg: letting OpenCV probe every backend (camera
        // and gphoto ones too) for a file that is not a video is slow and leaks.
        video_ = std::make_unique<cv::VideoCapture>(spec, cv::CAP_FFMPEG);
        video_path_ = spec;
        if (!video_->isOpened()) error_ = "cannot open '" + spec + "' as a video";
    }
    // Sorted by file name (they share a directory), so frame k is the k-th name.
    std::sort(files_.begin(), files_.end(), [](const std::string& a, const std::string& b) {
        return fs::path(a).filename() < fs::path(b).filename();
    });
}

FrameReader::~FrameReader() = default;

bool FrameReader::accept(cv::Mat& m, const std::string& source) {
    if (m.channels() == 3) {
        cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
    } else if (m.channels() == 4) {
        cv::cvtColor(m, m, cv::COLOR_BGRA2GRAY);
    } else if (m.channels() != 1) {
        error_ =
            "'" + source + "' has " + std::to_string(m.channels()) + " channels (expected gray or colour)";
        return false;
    }
    if (m.depth() != CV_8U && m.depth() != CV_16U) {
        error_ = "'" + source + "' is neither 8- nor 16-bit";
        return false;
    }
    if (index_ == 0) {
        first_size_ = m.size();
        first_name_ = source;
    } else if (m.size() != first_size_) {
        error_ = "frame '" + source + "' is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                 " but the first frame '" + first_name_ + "' is " + std::to_string(first_size_.width) + "x" +
                 std::to_string(first_size_.height);
        return false;
    }
    return true;
}

bool FrameReader::next(cv::Mat& gray) {
    if (!error_.empty()) return false;
    if (video_) {
        cv::Mat m;
        if (!video_->read(m) || m.empty()) return false;
        ++index_;
        char buf[32];
        std::snprintf(buf, sizeof buf, "frame_%06d.png", index_);
        name_ = buf;
        if (!accept(m, video_path_ + " frame " + std::to_string(index_))) return false;
        gray = m;
        return true;
    }
    if (next_file_ >= files_.size()) return false;
    const std::string& path = files_[next_file_++];
    ++index_;
    name_ = fs::path(path).filename().string();
    cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (m.empty()) {
        error_ = "cannot read image '" + path + "'";
        return false;
    }
    if (!accept(m, path)) return false;
    gray = m;
    return true;
}

}  // namespace emask::host
