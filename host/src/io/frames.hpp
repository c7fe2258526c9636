// Frame input for `emask track`: a glob of images (expanded here, not by the
// shell, so quoting is safe; sorted by file name) or a video file OpenCV can
// read. Frames are 8- or 16-bit gray; colour is converted to gray.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

namespace emask::host {

class FrameReader {
public:
    // Opens `spec`: a pattern with * ? or [ ] (matched against the file
    // names of its directory), a directory (all its .png files), a single
    // image, or a video. On error, error() names what is wrong.
    explicit FrameReader(const std::string& spec);
    ~FrameReader();
    FrameReader(const FrameReader&) = delete;
    FrameReader& operator=(const FrameReader&) = delete;

    const std::string& error() const { return error_; }

    // The next frame as CV_8UC1 or CV_16UC1; false at the end or on an
    // error (then error() is set: unreadable image, unsupported depth, or a
    // size different from the first frame, naming both).
    bool next(cv::Mat& gray);

    // A name for the frame last returned: its file name, or frame_NNNNNN.png for video.
    const std::string& name() const { return name_; }
    int index() const { return index_; }

private:
    bool accept(cv::Mat& m, const std::string& source);

    std::vector<std::string> files_;
    std::size_t next_file_ = 0;
    std::unique_ptr<cv::VideoCapture> video_;
    std::string video_path_;
    std::string error_;
    std::string name_;
    std::string first_name_;
    cv::Size first_size_;
    int index_ = -1;
};

}  // namespace emask::host
