// The host end of the appliance's USB-HID link for whole-daemon tests: the
// production client (host/src/device/device_client.hpp, emask_host_device),
// so every hil test exercises the code the `emask` CLI runs. The link is
// `hidsock:PATH` (emask-sim's virtual HID link).
#pragma once

#include <chrono>

#include "device/device_client.hpp"

namespace emask::firmware::daemon::testing {

using DeviceClient = host::device::DeviceClient;
using AssembledFrame = host::device::AssembledFrame;
using ReceivedStatus = host::device::ReceivedStatus;
using DeviceClientCounters = host::device::DeviceClientCounters;
using CommandPolicy = host::device::CommandPolicy;

// One try of `timeout`, no retries: a test's timeout is then the whole wait,
// as the tests were written.
inline CommandPolicy within(std::chrono::milliseconds timeout) { return CommandPolicy{timeout, 0}; }

}  // namespace emask::firmware::daemon::testing
