// A VirtualDrive on a simulated clock with every frame it sends recorded, and
// helpers that speak to it frame by frame as a master would.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "emask/protocol/canopen/sdo.hpp"
#include "emask/sim/virtual_drive.hpp"
#include "emask/sim/world.hpp"

namespace emask::sim::testing {

namespace co = protocol::canopen;
namespace ds = protocol::canopen::cia402;

struct Sent {
    co::CanFrame frame;
    drivers::MonotonicUs t_us;
};

struct DriveHarness {
    explicit DriveHarness(VirtualDriveOptions options = quiet_options(), std::uint64_t seed = 7);

    // No ripple and no stutter: exact kinematics for the protocol tests.
    static VirtualDriveOptions quiet_options();

    void run_us(drivers::MonotonicUs us, drivers::MonotonicUs step_us = 100);
    void deliver(const co::CanFrame& frame);  // at now, then a tick
    void nmt(co::NmtCommand command, std::uint8_t node = 1);
    void sync();
    // Expedited SDO; the reply frame (nullopt: none came).
    std::optional<co::CanFrame> sdo_raw(const co::CanFrame& request);
    // kNone or the abort code the drive answered with.
    co::SdoAbortCode sdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size);
    // The value, or the abort code in `abort`.
    std::uint32_t sdo_read(std::uint16_t index, std::uint8_t sub, co::SdoAbortCode* abort = nullptr);
    // Boots, writes the emask PDO mapping (drive_setup_writes) and starts.
    void bring_up_with_emask_mapping();
    void rpdo1(std::uint16_t controlword, std::int32_t target_velocity);
    void rpdo2(std::uint16_t controlword, std::int32_t target_position);
    // SYNC + RPDO every 10 ms for `us` with the given controlword (PV: RPDO1, else RPDO2).
    void cycle(drivers::MonotonicUs us, std::uint16_t controlword, std::int32_t value, bool rpdo2_frame);
    void enable(bool rpdo2_frame = false);

    std::vector<Sent> frames_with_id(std::uint32_t id) const;
    std::size_t count_id(std::uint32_t id) const { return frames_with_id(id).size(); }
    void clear() { sent.clear(); }

    World world;
    std::unique_ptr<VirtualDrive> drive;
    drivers::MonotonicUs now_us = 1'000'000;
    std::vector<Sent> sent;
};

double counts_per_deg();

}  // namespace emask::sim::testing
