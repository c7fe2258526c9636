// DaemonStateMachine: transitions, latching, causes and clear-fault.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "daemon/state/daemon_state.hpp"

namespace emask::firmware::daemon {
namespace {

using protocol::hid::DaemonState;
using protocol::hid::ResultCode;
namespace fault = protocol::hid::fault;

// A machine that records every transition it reports.
struct Recorded {
    std::vector<Transition> transitions;
    DaemonStateMachine machine{[this](const Transition& t) { transitions.push_back(t); }};
};

TEST(StateFaultBits, FatalAndWarningSplitTheDefinedBits) {
    EXPECT_EQ(kWarningFaultBits, (1U << 10) | (1U << 11));
    EXPECT_EQ(kFatalFaultBits, 0x3FFU);
    EXPECT_TRUE(is_fatal_fault(fault::kEstop));
    EXPECT_TRUE(is_fatal_fault(fault::kConfigFault | fault::kHidOverflow));
    EXPECT_FALSE(is_fatal_fault(fault::kHidOverflow | fault::kTrackerOverflow));
    EXPECT_FALSE(is_fatal_fault(0));
    EXPECT_FALSE(is_fatal_fault(1U << 12));  // reserved
}

TEST(StateMachine, BootsToIdleAndReportsTheTransition) {
    Recorded r;
    EXPECT_EQ(r.machine.state(), DaemonState::kBoot);
    EXPECT_TRUE(r.machine.finish_boot(1000));
    EXPECT_EQ(r.machine.state(), DaemonState::kIdle);
    ASSERT_EQ(r.transitions.size(), 1U);
    EXPECT_EQ(r.transitions[0].from, DaemonState::kBoot);
    EXPECT_EQ(r.transitions[0].to, DaemonState::kIdle);
    EXPECT_EQ(r.transitions[0].at_us, 1000U);
    EXPECT_FALSE(r.machine.finish_boot(2000));  // only once
    EXPECT_EQ(r.transitions.size(), 1U);
}

TEST(StateMachine, FaultDuringBootHoldsBootThenFaults) {
    Recorded r;
    r.machine.raise(fault::kCameraFault, "no camera at libcamera:0", 10);
    EXPECT_EQ(r.machine.state(), DaemonState::kBoot);
    EXPECT_TRUE(r.transitions.empty());
    EXPECT_EQ(r.machine.latched_faults(), fault::kCameraFault);
    EXPECT_TRUE(r.machine.finish_boot(20));
    EXPECT_EQ(r.machine.state(), DaemonState::kFault);
    ASSERT_EQ(r.transitions.size(), 1U);
    EXPECT_NE(r.transitions[0].reason.find("camera_fault"), std::string::npos);
}

TEST(StateMachine, EstopDuringBootEndsInEstopOrFault) {
    DaemonStateMachine pressed;
    pressed.raise(fault::kEstop, "e-stop pressed", 1);
    EXPECT_EQ(pressed.state(), DaemonState::kBoot);
    EXPECT_TRUE(pressed.finish_boot(2));
    EXPECT_EQ(pressed.state(), DaemonState::kEstop);

    DaemonStateMachine released;
    released.raise(fault::kEstop, "e-stop pressed", 1);
    released.cause_gone(fault::kEstop, 2);
    EXPECT_EQ(released.state(), DaemonState::kBoot);
    EXPECT_TRUE(released.finish_boot(3));
    EXPECT_EQ(released.state(), DaemonState::kFault);  // still latched: clear-fault needed
}

TEST(StateMachine, WarningDuringBootStillBootsToIdle) {
    DaemonStateMachine machine;
    machine.raise(fault::kHidOverflow, "host not polling", 1);
    EXPECT_TRUE(machine.finish_boot(2));
    EXPECT_EQ(machine.state(), DaemonState::kIdle);
    EXPECT_EQ(machine.latched_faults(), fault::kHidOverflow);
}

TEST(StateMachine, ActivitiesBeginFromIdleAndEndInIdle) {
    for (const DaemonState activity :
         {DaemonState::kHoming, DaemonState::kScanning, DaemonState::kTracking}) {
        Recorded r;
        r.machine.finish_boot(0);
        EXPECT_TRUE(r.machine.begin(activity, "host", 5));
        EXPECT_EQ(r.machine.state(), activity);
        EXPECT_FALSE(r.machine.begin(DaemonState::kTracking, "again", 6));  // no activity on top of another
        EXPECT_EQ(r.machine.state(), activity);
        EXPECT_TRUE(r.machine.end_activity("done", 7));
        EXPECT_EQ(r.machine.state(), DaemonState::kIdle);
        EXPECT_FALSE(r.machine.end_activity("done", 8));
        ASSERT_EQ(r.transitions.size(), 3U);
        EXPECT_EQ(r.transitions[1].reason, "host");
        EXPECT_EQ(r.transitions[2].reason, "done");
        EXPECT_EQ(r.transitions[2].at_us, 7U);
    }
}

TEST(StateMachine, HomingMayContinueIntoScanningOnly) {
    DaemonStateMachine machine;
    machine.finish_boot(0);
    ASSERT_TRUE(machine.begin(DaemonState::kHoming, "start-scan home-first", 1));
    EXPECT_FALSE(machine.begin(DaemonState::kTracking, "x", 2));
    EXPECT_FALSE(machine.begin(DaemonState::kHoming, "x", 2));
    EXPECT_TRUE(machine.begin(DaemonState::kScanning, "homed", 3));
    EXPECT_EQ(machine.state(), DaemonState::kScanning);
    EXPECT_FALSE(machine.begin(DaemonState::kScanning, "x", 4));
}

TEST(StateMachine, BeginRefusesNonActivitiesAndOtherStates) {
    DaemonStateMachine machine;
    EXPECT_FALSE(machine.begin(DaemonState::kScanning, "boot", 0));  // still Boot
    machine.finish_boot(0);
    for (const DaemonState not_activity :
         {DaemonState::kBoot, DaemonState::kIdle, DaemonState::kFault, DaemonState::kEstop}) {
        EXPECT_FALSE(machine.begin(not_activity, "x", 1));
        EXPECT_EQ(machine.state(), DaemonState::kIdle);
    }
    machine.raise(fault::kDriveFault, "drive fault 0x7500", 2);
    EXPECT_FALSE(machine.begin(DaemonState::kScanning, "x", 3));
    EXPECT_FALSE(machine.end_activity("x", 3));
    EXPECT_EQ(machine.state(), DaemonState::kFault);
}

TEST(StateMachine, FatalFaultStopsAnActivity) {
    Recorded r;
    r.machine.finish_boot(0);
    r.machine.begin(DaemonState::kScanning, "start-scan", 1);
    r.machine.raise(fault::kLightTimeout, "no answer from rtu:/dev/ttyAMA0", 2);
    EXPECT_EQ(r.machine.state(), DaemonState::kFault);
    ASSERT_EQ(r.transitions.size(), 3U);
    EXPECT_EQ(r.transitions[2].from, DaemonState::kScanning);
    EXPECT_EQ(r.transitions[2].reason, "light_timeout (no answer from rtu:/dev/ttyAMA0)");
    EXPECT_EQ(r.machine.latched_faults(), fault::kLightTimeout);
    EXPECT_EQ(r.machine.active_causes(), fault::kLightTimeout);
}

TEST(StateMachine, WarningsLatchWithoutChangingState) {
    Recorded r;
    r.machine.finish_boot(0);
    r.machine.begin(DaemonState::kTracking, "start-tracking", 1);
    r.machine.raise(fault::kHidOverflow | fault::kTrackerOverflow, "host not polling", 2);
    EXPECT_EQ(r.machine.state(), DaemonState::kTracking);
    EXPECT_EQ(r.machine.latched_faults(), kWarningFaultBits);
    EXPECT_EQ(r.transitions.size(), 2U);
}

TEST(StateMachine, RaisingAnActiveBitAgainChangesNothing) {
    Recorded r;
    r.machine.finish_boot(0);
    r.machine.raise(fault::kDriveHeartbeat, "first", 1);
    r.machine.raise(fault::kDriveHeartbeat, "second", 2);
    EXPECT_EQ(r.transitions.size(), 2U);  // boot, fault: no duplicate
    EXPECT_EQ(r.machine.fault_reason(2), "first");
    // Once the cause went, a new raise is a new event with its own reason.
    r.machine.cause_gone(fault::kDriveHeartbeat, 3);
    r.machine.raise(fault::kDriveHeartbeat, "third", 4);
    EXPECT_EQ(r.machine.fault_reason(2), "third");
}

TEST(StateMachine, ReservedBitsAreIgnored) {
    DaemonStateMachine machine;
    machine.finish_boot(0);
    machine.raise(1U << 20, "reserved", 1);
    EXPECT_EQ(machine.state(), DaemonState::kIdle);
    EXPECT_EQ(machine.latched_faults(), 0U);
    EXPECT_EQ(machine.fault_reason(20), "");
}

TEST(StateMachine, EstopOverridesEverything) {
    for (const DaemonState start : {DaemonState::kIdle, DaemonState::kScanning, DaemonState::kFault}) {
        DaemonStateMachine machine;
        machine.finish_boot(0);
        if (start == DaemonState::kScanning) machine.begin(start, "scan", 1);
        if (start == DaemonState::kFault) machine.raise(fault::kStorageFault, "disk full", 1);
        machine.raise(fault::kEstop, "e-stop pressed", 2);
        EXPECT_EQ(machine.state(), DaemonState::kEstop) << protocol::hid::to_string(start);
    }
}

TEST(StateMachine, FaultsInEstopLatchButStayInEstop) {
    Recorded r;
    r.machine.finish_boot(0);
    r.machine.raise(fault::kEstop, "e-stop pressed", 1);
    r.machine.raise(fault::kDriveFault, "quick stop", 2);
    EXPECT_EQ(r.machine.state(), DaemonState::kEstop);
    EXPECT_EQ(r.machine.latched_faults(), fault::kEstop | fault::kDriveFault);
    EXPECT_EQ(r.transitions.size(), 2U);
}

TEST(StateMachine, EstopReleaseGoesToFaultAndClearGoesToIdle) {
    Recorded r;
    r.machine.finish_boot(0);
    r.machine.raise(fault::kEstop, "e-stop pressed", 1);
    // Pressed: clear-fault cannot clear it.
    auto refused = r.machine.clear(0, 2);
    EXPECT_EQ(refused.code, ResultCode::kFaultActive);
    EXPECT_EQ(refused.cleared, 0U);
    EXPECT_EQ(refused.still_active, fault::kEstop);
    EXPECT_EQ(r.machine.state(), DaemonState::kEstop);

    r.machine.cause_gone(fault::kEstop, 3);
    EXPECT_EQ(r.machine.state(), DaemonState::kFault);
    EXPECT_EQ(r.machine.latched_faults(), fault::kEstop);
    EXPECT_EQ(r.machine.active_causes(), 0U);

    const auto cleared = r.machine.clear(0, 4);
    EXPECT_EQ(cleared.code, ResultCode::kOk);
    EXPECT_EQ(cleared.cleared, fault::kEstop);
    EXPECT_EQ(cleared.still_active, 0U);
    EXPECT_EQ(r.machine.state(), DaemonState::kIdle);
    ASSERT_EQ(r.transitions.size(), 4U);
    EXPECT_EQ(r.transitions[2].from, DaemonState::kEstop);
    EXPECT_EQ(r.transitions[2].to, DaemonState::kFault);
    EXPECT_EQ(r.transitions[3].to, DaemonState::kIdle);
    EXPECT_EQ(r.transitions[3].at_us, 4U);
}

TEST(StateMachine, ClearKeepsActiveBitsAndClearsTheOthers) {
    DaemonStateMachine machine;
    machine.finish_boot(0);
    machine.raise(fault::kLightOvertemp, "coax 92.0 degC", 1);
    machine.raise(fault::kCameraStall, "no frame for 500 ms", 2);
    machine.cause_gone(fault::kCameraStall, 3);

    const auto partial = machine.clear(0, 4);
    EXPECT_EQ(partial.code, ResultCode::kFaultActive);
    EXPECT_EQ(partial.cleared, fault::kCameraStall);
    EXPECT_EQ(partial.still_active, fault::kLightOvertemp);
    EXPECT_EQ(machine.latched_faults(), fault::kLightOvertemp);
    EXPECT_EQ(machine.state(), DaemonState::kFault);

    machine.cause_gone(fault::kLightOvertemp, 5);
    const auto rest = machine.clear(fault::kLightOvertemp, 6);
    EXPECT_EQ(rest.code, ResultCode::kOk);
    EXPECT_EQ(rest.cleared, fault::kLightOvertemp);
    EXPECT_EQ(machine.latched_faults(), 0U);
    EXPECT_EQ(machine.state(), DaemonState::kIdle);
}

TEST(StateMachine, ClearWithAMaskLeavesOtherBitsLatched) {
    DaemonStateMachine machine;
    machine.finish_boot(0);
    machine.raise(fault::kDriveFault | fault::kStorageFault, "both", 1);
    machine.cause_gone(fault::kDriveFault | fault::kStorageFault, 2);
    const auto one =
        machine.clear(fault::kDriveFault | fault::kConfigFault, 3);  // config not latched: ignored
    EXPECT_EQ(one.code, ResultCode::kOk);
    EXPECT_EQ(one.cleared, fault::kDriveFault);
    EXPECT_EQ(one.still_active, 0U);
    EXPECT_EQ(machine.latched_faults(), fault::kStorageFault);
    EXPECT_EQ(machine.state(), DaemonState::kFault);  // a fatal bit is still latched
}

TEST(StateMachine, ClearingOnlyWarningsLeavesFaultState) {
    DaemonStateMachine machine;
    machine.finish_boot(0);
    machine.raise(fault::kHidOverflow, "host slow", 1);
    machine.raise(fault::kConfigFault, "bad limits", 2);
    machine.cause_gone(fault::kHidOverflow, 3);
    const auto warn = machine.clear(fault::kHidOverflow, 4);
    EXPECT_EQ(warn.code, ResultCode::kOk);
    EXPECT_EQ(warn.cleared, fault::kHidOverflow);
    EXPECT_EQ(machine.state(), DaemonState::kFault);
}

TEST(StateMachine, ClearDuringActivityClearsWarningsOnly) {
    Recorded r;
    r.machine.finish_boot(0);
    r.machine.begin(DaemonState::kTracking, "start-tracking", 1);
    r.machine.raise(fault::kTrackerOverflow, "40 spots > 32", 2);
    r.machine.cause_gone(fault::kTrackerOverflow, 3);
    const auto result = r.machine.clear(0, 4);
    EXPECT_EQ(result.code, ResultCode::kOk);
    EXPECT_EQ(result.cleared, fault::kTrackerOverflow);
    EXPECT_EQ(r.machine.state(), DaemonState::kTracking);
    EXPECT_EQ(r.transitions.size(), 2U);
}

TEST(StateMachine, DescribesLatchedFaultsWithReasons) {
    DaemonStateMachine machine;
    EXPECT_EQ(machine.describe_faults(), "none");
    machine.raise(fault::kLightTimeout, "no answer", 1);
    machine.raise(fault::kEstop, "e-stop pressed", 2);
    EXPECT_EQ(machine.describe_faults(), "estop (e-stop pressed), light_timeout (no answer)");
    EXPECT_EQ(machine.fault_reason(0), "e-stop pressed");
    EXPECT_EQ(machine.fault_reason(5), "no answer");
    EXPECT_EQ(machine.fault_reason(1), "");
    EXPECT_EQ(machine.fault_reason(99), "");
}

TEST(StateMachine, WorksWithoutAListener) {
    DaemonStateMachine machine;
    EXPECT_TRUE(machine.finish_boot(0));
    machine.raise(fault::kEstop, "pressed", 1);
    EXPECT_EQ(machine.state(), DaemonState::kEstop);
}

}  // namespace
}  // namespace emask::firmware::daemon
