// A progress display on stderr for long device operations (a scan, a
// session pull). On a terminal: one line redrawn with `\r` — a bar, the
// percentage, the rate and the time left — at most 10 times a second. Into a
// file or a pipe: a plain line each time another 10 % is reached, so logs
// stay short and readable.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

#include "emask/drivers/clock.hpp"

namespace emask::host::cli {

enum class ProgressUnit : std::uint8_t {
    kBytes,  // shown as KiB/MiB, rate in MiB/s
    kCount,  // shown as plain numbers with the unit name given
};

class ProgressBar {
public:
    // `label` starts every line ("scan", "pull panorama.png"); `count_unit`
    // names a kCount unit ("columns"). `tty`: redraw one line, else a line
    // per 10 %.
    ProgressBar(std::ostream& out, std::string label, ProgressUnit unit, bool tty,
                std::string count_unit = "");
    ~ProgressBar();
    ProgressBar(const ProgressBar&) = delete;
    ProgressBar& operator=(const ProgressBar&) = delete;

    // Whether stderr is a terminal (the default for `tty`).
    static bool stderr_is_tty();

    // `done` of `total` at host time `now_us` (the first call starts the
    // clock for the rate). total 0 shows nothing but the label.
    void update(std::uint64_t done, std::uint64_t total, drivers::MonotonicUs now_us);
    void update(std::uint64_t done, std::uint64_t total) { update(done, total, drivers::monotonic_now_us()); }
    // Ends the display (a newline after a terminal bar). Idempotent; the
    // destructor calls it.
    void finish();

private:
    std::string amount(std::uint64_t value) const;
    std::string rate_and_eta(std::uint64_t done, std::uint64_t total, drivers::MonotonicUs now_us) const;

    std::ostream& out_;
    std::string label_;
    ProgressUnit unit_;
    bool tty_;
    std::string count_unit_;
    bool started_ = false;
    bool drawn_ = false;
    bool finished_ = false;
    drivers::MonotonicUs start_us_ = 0;
    std::uint64_t start_done_ = 0;
    drivers::MonotonicUs last_draw_us_ = 0;
    int last_decile_ = 0;
};

}  // namespace emask::host::cli
