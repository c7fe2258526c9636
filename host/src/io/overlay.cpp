#include "io/overlay.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace emask::host {

cv::Mat draw_overlay(const cv::Mat& gray, std::span<const tracker::Spot> spots) {
    cv::Mat g8;
    if (gray.depth() == CV_16U) {
        double max_v = 0;
        cv::minMaxLoc(gray, nullptr, &max_v);
        gray.convertTo(g8, CV_8U, max_v > 0 ? 255.0 / max_v : 1.0);
    } else {
        g8 = gray;
    }
    cv::Mat bgr;
    cv::cvtColor(g8, bgr, cv::COLOR_GRAY2BGR);
    const int arm = std::max(4, std::min(bgr.cols, bgr.rows) / 80);
    for (const tracker::Spot& s : spots) {
        cv::Scalar colour(0, 255, 0);                                                      // tracked: green
        if (s.state == tracker::SpotState::kReacquired) colour = cv::Scalar(0, 255, 255);  // yellow
        if (s.state == tracker::SpotState::kLost) colour = cv::Scalar(0, 0, 255);          // red
        if (!std::isfinite(s.x_px) || !std::isfinite(s.y_px)) continue;
        const cv::Point c(static_cast<int>(std::lround(s.x_px)), static_cast<int>(std::lround(s.y_px)));
        cv::line(bgr, c - cv::Point(arm, 0), c + cv::Point(arm, 0), colour, 1, cv::LINE_AA);
        cv::line(bgr, c - cv::Point(0, arm), c + cv::Point(0, arm), colour, 1, cv::LINE_AA);
        cv::putText(bgr, std::to_string(s.id), c + cv::Point(arm + 2, -2), cv::FONT_HERSHEY_PLAIN, 0.8,
                    colour, 1, cv::LINE_AA);
    }
    return bgr;
}

bool write_overlay(const std::string& path, const cv::Mat& gray, std::span<const tracker::Spot> spots,
                   std::string& error) {
    try {
        if (cv::imwrite(path, draw_overlay(gray, spots))) return true;
        error = "cannot write the overlay '" + path + "'";
    } catch (const cv::Exception& e) {
        error = "cannot write the overlay '" + path + "': " + e.what();
    }
    return false;
}

}  // namespace emask::host
