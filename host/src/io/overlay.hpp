// Williams' fig. 16 for a person to look at: each frame with a tracking cross
// per spot, coloured by state (green tracked, yellow reacquired, red lost at
// its last known position), and the spot's id beside it.
#pragma once

#include <span>
#include <string>

#include <opencv2/core.hpp>

#include "emask/tracker/tracker.hpp"

namespace emask::host {

// An 8-bit BGR picture of the gray frame (16-bit scaled to its maximum) with the crosses.
cv::Mat draw_overlay(const cv::Mat& gray, std::span<const tracker::Spot> spots);

// Writes the overlay as a PNG; returns false (and sets error) when it cannot.
bool write_overlay(const std::string& path, const cv::Mat& gray, std::span<const tracker::Spot> spots,
                   std::string& error);

}  // namespace emask::host
