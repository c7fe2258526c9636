#include "cli/device_progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <utility>

namespace emask::host::cli {

namespace {

constexpr int kBarWidth = 30;
constexpr drivers::MonotonicUs kRedrawUs = 100'000;  // a terminal need not see more than 10 updates/s

// One number with a fixed number of decimals ("%.1f").
std::string fixed(double value, int decimals) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
    return buf;
}

std::string duration(double seconds) {
    if (seconds < 60.0) return fixed(seconds, 0) + " s";
    const auto whole = static_cast<long>(seconds + 0.5);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%ld min %02ld s", whole / 60, whole % 60);
    return buf;
}

}  // namespace

ProgressBar::ProgressBar(std::ostream& out, std::string label, ProgressUnit unit, bool tty,
                         std::string count_unit)
    : out_(out), label_(std::move(label)), unit_(unit), tty_(tty), count_unit_(std::move(count_unit)) {}

ProgressBar::~ProgressBar() { finish(); }

bool ProgressBar::stderr_is_tty() { return ::isatty(STDERR_FILENO) == 1; }

std::string ProgressBar::amount(std::uint64_t value) const {
    if (unit_ == ProgressUnit::kCount)
        return std::to_string(value) + (count_unit_.empty() ? "" : " " + count_unit_);
    const auto v = static_cast<double>(value);
    if (value < 1024) return std::to_string(value) + " B";
    if (value < 1024 * 1024) return fixed(v / 1024.0, 1) + " KiB";
    return fixed(v / (1024.0 * 1024.0), 1) + " MiB";
}

std::string ProgressBar::rate_and_eta(std::uint64_t done, std::uint64_t total,
                                      drivers::MonotonicUs now_us) const {
    const double elapsed_s = static_cast<double>(now_us - start_us_) / 1e6;
    const double moved = static_cast<double>(done > start_done_ ? done - start_done_ : 0);
    if (elapsed_s < 0.2 || moved <= 0.0) return "";
    const double rate = moved / elapsed_s;
    std::string text = unit_ == ProgressUnit::kBytes ? fixed(rate / (1024.0 * 1024.0), 2) + " MiB/s"
                                                     : fixed(rate, 0) + " " + count_unit_ + "/s";
    if (done < total) text += ", ETA " + duration(static_cast<double>(total - done) / rate);
    return text;
}

void ProgressBar::update(std::uint64_t done, std::uint64_t total, drivers::MonotonicUs now_us) {
    if (finished_) return;
    if (!started_) {
        started_ = true;
        start_us_ = now_us;
        start_done_ = done;
    }
    if (total == 0) return;
    done = std::min(done, total);
    const double fraction = static_cast<double>(done) / static_cast<double>(total);
    const std::string tail = rate_and_eta(done, total, now_us);
    if (tty_) {
        if (drawn_ && done < total && now_us - last_draw_us_ < kRedrawUs) return;
        last_draw_us_ = now_us;
        const int filled = static_cast<int>(fraction * kBarWidth);
        out_ << "\r" << label_ << " [" << std::string(static_cast<std::size_t>(filled), '#')
             << std::string(static_cast<std::size_t>(kBarWidth - filled), '.') << "] "
             << fixed(fraction * 100.0, 1) + " %"
             << "  " << amount(done) << " / " << amount(total);
        if (!tail.empty()) out_ << "  " << tail;
        out_ << "\x1b[K" << std::flush;  // erase what a longer previous line left
        drawn_ = true;
        return;
    }
    const int decile = static_cast<int>(fraction * 10.0 + 1e-9);
    if (decile <= last_decile_) return;
    last_decile_ = decile;
    out_ << label_ << ": " << decile * 10 << " % (" << amount(done) << " of " << amount(total);
    if (!tail.empty()) out_ << ", " << tail;
    out_ << ")\n" << std::flush;
}

void ProgressBar::finish() {
    if (finished_) return;
    finished_ = true;
    if (tty_ && drawn_) out_ << "\n" << std::flush;
}

}  // namespace emask::host::cli
