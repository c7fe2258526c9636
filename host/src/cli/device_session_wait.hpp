// Waiting for a session the daemon has just ended to be stored: it is listed
// (and can be fetched) only once the daemon has finalized it, a moment after
// the state left scanning/tracking (docs/firmware-store.md).
#pragma once

#include <chrono>
#include <cstdint>

#include "device/device_client.hpp"
#include "device/session_pull.hpp"

namespace emask::host::cli {

// Polls list-sessions until `session_id` is listed. Errors: kTimeout naming
// the session (and the last list error, if any).
drivers::Expected<protocol::hid::SessionEntry> wait_until_listed(device::DeviceClient& client,
                                                                 std::uint32_t session_id,
                                                                 std::chrono::milliseconds timeout);

// Pulls `session_id` into `dir` with a progress bar on stderr. Throws
// CommandFailure with exit_code_for() of pull_session's error.
device::PullResult pull_with_progress(device::DeviceClient& client, std::uint32_t session_id,
                                      const std::string& dir);

}  // namespace emask::host::cli
