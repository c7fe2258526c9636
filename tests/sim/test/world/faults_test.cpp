#include <gtest/gtest.h>

#include <set>

#include "emask/sim/world.hpp"

namespace emask::sim {
namespace {

drivers::Status apply(World& w, std::string_view text) {
    std::string name;
    std::vector<std::string> args;
    if (drivers::Status s = split_fault_text(text, name, args); !s) return s;
    return apply_fault(w, name, args);
}

TEST(Faults, SplitsNameAndArgumentsInBothSpellings) {
    std::string name;
    std::vector<std::string> args;
    ASSERT_TRUE(split_fault_text("can.drop=5", name, args));
    EXPECT_EQ(name, "can.drop");
    EXPECT_EQ(args, std::vector<std::string>{"5"});
    ASSERT_TRUE(split_fault_text("  drive.fault   0x8611 ", name, args));
    EXPECT_EQ(name, "drive.fault");
    EXPECT_EQ(args, std::vector<std::string>{"0x8611"});
    EXPECT_FALSE(split_fault_text("   ", name, args));
}

TEST(Faults, SetsEveryParameter) {
    World w(1);
    ASSERT_TRUE(apply(w, "can.drop 12.5"));
    EXPECT_DOUBLE_EQ(w.faults.can_drop_pct.load(), 12.5);
    ASSERT_TRUE(apply(w, "can.delay 20"));
    EXPECT_EQ(w.faults.can_delay_ms.load(), 20U);
    ASSERT_TRUE(apply(w, "drive.heartbeat_stop"));
    EXPECT_TRUE(w.faults.drive_heartbeat_stop.load());
    ASSERT_TRUE(apply(w, "drive.heartbeat_stop off"));
    EXPECT_FALSE(w.faults.drive_heartbeat_stop.load());
    ASSERT_TRUE(apply(w, "drive.heartbeat_stop on"));
    EXPECT_TRUE(w.faults.drive_heartbeat_stop.load());
    ASSERT_TRUE(apply(w, "drive.fault 0x8611"));
    ASSERT_TRUE(apply(w, "drive.fault 0x7500"));
    EXPECT_EQ(w.faults.drive_fault_code.load(), 0x7500U);
    EXPECT_EQ(w.faults.drive_fault_serial.load(), 2U);
    ASSERT_TRUE(apply(w, "drive.stall on"));
    EXPECT_TRUE(w.faults.drive_stall.load());
    ASSERT_TRUE(apply(w, "modbus.timeout on"));
    ASSERT_TRUE(apply(w, "modbus.timeout off"));
    EXPECT_FALSE(w.faults.modbus_timeout.load());
    ASSERT_TRUE(apply(w, "modbus.crc_errors 100"));
    EXPECT_DOUBLE_EQ(w.faults.modbus_crc_errors_pct.load(), 100.0);
    ASSERT_TRUE(apply(w, "modbus.exception 4"));
    EXPECT_EQ(w.faults.modbus_exception_code.load(), 4U);
    ASSERT_TRUE(apply(w, "light.overtemp on"));
    EXPECT_TRUE(w.faults.light_overtemp.load());
    ASSERT_TRUE(apply(w, "camera.drop 0"));
    ASSERT_TRUE(apply(w, "camera.timestamp_jitter 250"));
    EXPECT_EQ(w.faults.camera_timestamp_jitter_us.load(), 250U);
    const auto before = drivers::monotonic_now_us();
    ASSERT_TRUE(apply(w, "camera.stall 500"));
    const auto until = w.faults.camera_stall_until_us.load();
    EXPECT_GE(until, before + 500'000);
    EXPECT_LE(until, drivers::monotonic_now_us() + 500'000);
    ASSERT_TRUE(apply(w, "gpio.estop on"));
    EXPECT_TRUE(w.gpio.level(SimLine::kEstop));
    ASSERT_TRUE(apply(w, "gpio.estop off"));
    EXPECT_FALSE(w.gpio.level(SimLine::kEstop));
    ASSERT_TRUE(apply(w, "hid.unplug"));
    EXPECT_TRUE(w.faults.hid_unplugged.load());
    ASSERT_TRUE(apply(w, "hid.replug"));
    EXPECT_FALSE(w.faults.hid_unplugged.load());
    EXPECT_EQ(w.faults.hid_plug_serial.load(), 2U);
}

TEST(Faults, RefusesBadInputNamingTheFault) {
    World w(1);
    const auto message = [&](std::string_view text) { return apply(w, text).message(); };
    EXPECT_NE(message("can.drop 101").find("can.drop"), std::string::npos);
    EXPECT_NE(message("can.drop 101").find("0..100"), std::string::npos);
    EXPECT_NE(message("can.drop -1").find("out of range"), std::string::npos);
    EXPECT_NE(message("can.drop five").find("not a number"), std::string::npos);
    EXPECT_NE(message("can.drop").find("takes argument PCT"), std::string::npos);
    EXPECT_NE(message("drive.heartbeat_stop now").find("on or off"), std::string::npos);
    EXPECT_NE(message("drive.heartbeat_stop on off").find("drive.heartbeat_stop"), std::string::npos);
    EXPECT_NE(message("drive.fault 0x0fff").find("out of range"), std::string::npos);
    EXPECT_NE(message("modbus.exception 12").find("out of range"), std::string::npos);
    EXPECT_NE(message("gpio.estop maybe").find("on or off"), std::string::npos);
    EXPECT_NE(message("gpio.button hold").find("press"), std::string::npos);
    const std::string unknown = message("warp.core breach");
    EXPECT_NE(unknown.find("unknown fault 'warp.core'"), std::string::npos);
    EXPECT_NE(unknown.find("hid.replug"), std::string::npos);  // lists the known ones
    EXPECT_DOUBLE_EQ(w.faults.can_drop_pct.load(), 0.0);       // nothing changed
}

TEST(Faults, CatalogueNamesAreUniqueAndAllApply) {
    std::set<std::string_view> names;
    World w(1);
    for (const FaultInfo& f : fault_catalogue()) {
        EXPECT_TRUE(names.insert(f.name).second) << f.name;
        EXPECT_FALSE(f.help.empty()) << f.name;
        std::vector<std::string> args;
        if (f.args == "PCT" || f.args == "MS" || f.args == "US") args = {"1"};
        if (f.args == "CODE") args = {f.name == "drive.fault" ? "0x8611" : "2"};
        if (f.args == "on|off") args = {"on"};
        if (f.args == "press") args = {"press"};
        EXPECT_TRUE(apply_fault(w, f.name, args)) << f.name;
    }
    EXPECT_EQ(names.size(), 16U);
    EXPECT_EQ(describe_faults(w).size(), 14U);
}

}  // namespace
}  // namespace emask::sim
