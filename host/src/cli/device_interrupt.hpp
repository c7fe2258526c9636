// Ctrl-C for the device commands that run until something happens (scan,
// status --watch): SIGINT only sets a flag (nothing else is safe in a signal
// handler); the command's loop sees it and stops the device properly.
#pragma once

namespace emask::host::cli {

// Installs the flag-setting SIGINT/SIGTERM handler for this object's life,
// then puts back what was there before.
class InterruptGuard {
public:
    InterruptGuard();
    ~InterruptGuard();
    InterruptGuard(const InterruptGuard&) = delete;
    InterruptGuard& operator=(const InterruptGuard&) = delete;

    // True once SIGINT or SIGTERM arrived.
    static bool interrupted() noexcept;
    // From now on a second Ctrl-C ends the process at once (the default
    // action): after the first one the command is already winding down and
    // a user pressing again means "now".
    static void let_next_one_kill() noexcept;
};

}  // namespace emask::host::cli
