// hid_init() once per process, hid_exit() after the last user: every
// enumeration and every host endpoint holds a session while it uses hidapi.
#pragma once

#include <memory>
#include <mutex>

#include "emask/drivers/status.hpp"

namespace emask::drivers {

class HidApiSession {
public:
    // The process's session, initialising hidapi if no other is alive.
    // Errors: kIo with hid_error(NULL)'s text when hid_init() fails.
    static Expected<std::shared_ptr<HidApiSession>> acquire();

    // hidapi keeps the error of hid_enumerate()/hid_open_path() in one global
    // string (hid_error(NULL)): hold this lock from such a call until its
    // error text has been read.
    static std::mutex& global_calls();

    HidApiSession(const HidApiSession&) = delete;
    HidApiSession& operator=(const HidApiSession&) = delete;

private:
    HidApiSession() = default;
};

}  // namespace emask::drivers
