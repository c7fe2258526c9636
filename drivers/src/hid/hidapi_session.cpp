#include "hidapi_session.hpp"

#include <hidapi/hidapi.h>

#include <string>

#include "emask/drivers/hidapi_endpoint.hpp"

namespace emask::drivers {
namespace {

// Guards `users` and the hid_init()/hid_exit() pair.
std::mutex& init_mutex() {
    static std::mutex m;
    return m;
}
int users = 0;  // live sessions

void release_session(HidApiSession* session) {
    delete session;
    const std::lock_guard lock(init_mutex());
    if (--users == 0) hid_exit();
}

}  // namespace

std::mutex& HidApiSession::global_calls() {
    static std::mutex m;
    return m;
}

Expected<std::shared_ptr<HidApiSession>> HidApiSession::acquire() {
    const std::lock_guard lock(init_mutex());
    if (users == 0 && hid_init() != 0) {
        return Status(StatusCode::kIo, "hidapi: hid_init failed: " + wide_to_utf8(hid_error(nullptr)));
    }
    ++users;
    return std::shared_ptr<HidApiSession>(new HidApiSession, release_session);
}

}  // namespace emask::drivers
