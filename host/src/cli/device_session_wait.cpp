#include "cli/device_session_wait.hpp"

#include <iostream>

#include "cli/device_options.hpp"
#include "cli/device_progress.hpp"
#include "device/session_pull.hpp"

namespace emask::host::cli {

drivers::Expected<protocol::hid::SessionEntry> wait_until_listed(device::DeviceClient& client,
                                                                 std::uint32_t session_id,
                                                                 std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    std::string last = "not listed";
    for (;;) {
        auto sessions = client.list_sessions();
        if (sessions) {
            for (const protocol::hid::SessionEntry& e : *sessions)
                if (e.session_id == session_id) return e;
        } else {
            last = sessions.status().message();
        }
        if (std::chrono::steady_clock::now() > end)
            return drivers::Status(drivers::StatusCode::kTimeout,
                                   "session " + std::to_string(session_id) + " was not stored within " +
                                       std::to_string(timeout.count() / 1000) + " s (" + last + ")");
        client.pump(std::chrono::milliseconds(250));
    }
}

device::PullResult pull_with_progress(device::DeviceClient& client, std::uint32_t session_id,
                                      const std::string& dir) {
    ProgressBar bar(std::cerr, "pull session " + std::to_string(session_id), ProgressUnit::kBytes,
                    ProgressBar::stderr_is_tty());
    auto pulled = device::pull_session(
        client, session_id, dir,
        [&bar](const std::string& /*name*/, std::uint64_t /*file_done*/, std::uint64_t /*file_total*/,
               std::uint64_t all_done, std::uint64_t all_total) { bar.update(all_done, all_total); });
    bar.finish();
    if (!pulled)
        throw CommandFailure(exit_code_for(pulled.status()),
                             "pulling session " + std::to_string(session_id) + " into '" + dir +
                                 "': " + pulled.status().message() + " (run the pull again to resume)");
    return std::move(*pulled);
}

}  // namespace emask::host::cli
