// Light channel names, the default register map (a hand-written table from
// docs/protocol-modbus.md) and validate(): overlaps and out-of-range
// addresses refused naming the field.
#include <gtest/gtest.h>

#include <random>

#include "emask/protocol/modbus/light_channel.hpp"
#include "emask/protocol/modbus/register_map.hpp"
#include "test_util.hpp"

namespace emask::protocol::modbus {
namespace {

using test::fails_with;

TEST(modbus_LightChannel, NamesBothWays) {
    EXPECT_STREQ(to_string(LightChannel::kCoax), "coax");
    EXPECT_STREQ(to_string(LightChannel::kPhoto), "photo");
    EXPECT_STREQ(to_string(LightChannel::kLine), "line");
    EXPECT_STREQ(to_string(static_cast<LightChannel>(3)), "unknown");
    for (LightChannel c : kAllLightChannels) EXPECT_EQ(*parse_light_channel(to_string(c)), c);
    EXPECT_EQ(*parse_light_channel("photo"), LightChannel::kPhoto);
    for (const char* bad : {"", "Coax", "coax ", "phot", "lines", "unknown", "0"}) {
        EXPECT_TRUE(fails_with(parse_light_channel(bad), ErrorCode::kFieldOutOfRange, "LightChannel")) << bad;
    }
    EXPECT_EQ(index_of(LightChannel::kLine), 2U);
}

TEST(modbus_RegisterMap, DefaultMapIsTheDocumentedTable) {
    const RegisterMap m = default_map();
    // coils
    EXPECT_EQ(m.channel(LightChannel::kCoax).enable, 0U);
    EXPECT_EQ(m.channel(LightChannel::kPhoto).enable, 1U);
    EXPECT_EQ(m.channel(LightChannel::kLine).enable, 2U);
    // holding registers
    EXPECT_EQ(m.watchdog_timeout_ms, 0U);
    EXPECT_EQ(m.watchdog_feed, 1U);
    struct Holding {
        LightChannel c;
        std::uint32_t intensity, mode, width, duty;
    };
    for (const Holding& h :
         {Holding{LightChannel::kCoax, 2, 3, 4, 6}, Holding{LightChannel::kPhoto, 7, 8, 9, 11},
          Holding{LightChannel::kLine, 12, 13, 14, 16}}) {
        EXPECT_EQ(m.channel(h.c).intensity_permille, h.intensity) << to_string(h.c);
        EXPECT_EQ(m.channel(h.c).strobe_mode, h.mode) << to_string(h.c);
        EXPECT_EQ(m.channel(h.c).strobe_width_us, h.width) << to_string(h.c);
        EXPECT_EQ(m.channel(h.c).max_duty_permille, h.duty) << to_string(h.c);
    }
    // input registers
    EXPECT_EQ(m.device_id, 0U);
    EXPECT_EQ(m.firmware_version, 1U);
    EXPECT_EQ(m.device_fault_flags, 2U);
    EXPECT_EQ(m.channel(LightChannel::kCoax).temperature_0p1c, 3U);
    EXPECT_EQ(m.channel(LightChannel::kCoax).fault_flags, 4U);
    EXPECT_EQ(m.channel(LightChannel::kPhoto).temperature_0p1c, 5U);
    EXPECT_EQ(m.channel(LightChannel::kPhoto).fault_flags, 6U);
    EXPECT_EQ(m.channel(LightChannel::kLine).temperature_0p1c, 7U);
    EXPECT_EQ(m.channel(LightChannel::kLine).fault_flags, 8U);
}

TEST(modbus_RegisterMap, DefaultMapValidates) {
    auto r = validate(default_map());
    ASSERT_TRUE(r.ok()) << r.error().message();
    EXPECT_EQ(*r, default_map());
}

TEST(modbus_RegisterMap, FieldsListEveryFieldOnce) {
    const RegisterFields fields = register_fields(default_map());
    int coils = 0, holding = 0, input = 0, wide = 0;
    for (const RegisterField& f : fields) {
        coils += f.table == ModbusTable::kCoil ? f.width : 0;
        holding += f.table == ModbusTable::kHoldingRegister ? f.width : 0;
        input += f.table == ModbusTable::kInputRegister ? f.width : 0;
        wide += f.width == 2;
    }
    EXPECT_EQ(coils, 3);
    EXPECT_EQ(holding, 17);
    EXPECT_EQ(input, 9);
    EXPECT_EQ(wide, 3);
    EXPECT_STREQ(fields[3].name, "RegisterMap.coax.strobe_width_us");
    EXPECT_STREQ(fields[7 + 1].name, "RegisterMap.photo.intensity_permille");
    EXPECT_STREQ(fields.back().name, "RegisterMap.device_fault_flags");
}

TEST(modbus_RegisterMap, OverlapsAreRefusedNamingTheLaterField) {
    RegisterMap m = default_map();
    m.channel(LightChannel::kPhoto).intensity_permille = 2;  // coax intensity
    auto r = validate(m);
    EXPECT_TRUE(fails_with(r, ErrorCode::kInconsistent, "RegisterMap.photo.intensity_permille"));
    EXPECT_EQ(r.error().offset, 2U);

    m = default_map();
    m.channel(LightChannel::kPhoto).intensity_permille = 5;  // low word of coax strobe width
    r = validate(m);
    EXPECT_TRUE(fails_with(r, ErrorCode::kInconsistent, "RegisterMap.photo.intensity_permille"));
    EXPECT_EQ(r.error().offset, 5U);

    m = default_map();
    m.channel(LightChannel::kCoax).strobe_width_us = 1;  // covers 1 (watchdog feed) and 2 (intensity)
    EXPECT_TRUE(fails_with(validate(m), ErrorCode::kInconsistent, "RegisterMap.coax.strobe_width_us"));

    m = default_map();
    m.channel(LightChannel::kLine).enable = 0;
    EXPECT_TRUE(fails_with(validate(m), ErrorCode::kInconsistent, "RegisterMap.line.enable"));

    m = default_map();
    m.device_id = 3;  // coax temperature
    EXPECT_TRUE(fails_with(validate(m), ErrorCode::kInconsistent, "RegisterMap.device_id"));

    m = default_map();
    m.watchdog_feed = 16;  // line max duty
    EXPECT_TRUE(fails_with(validate(m), ErrorCode::kInconsistent, "RegisterMap.watchdog_feed"));
}

TEST(modbus_RegisterMap, TablesAreSeparateAddressSpaces) {
    RegisterMap m = default_map();
    // coil 2, holding 2 and input 2 are three different things
    ASSERT_EQ(m.channel(LightChannel::kLine).enable, 2U);
    ASSERT_EQ(m.channel(LightChannel::kCoax).intensity_permille, 2U);
    ASSERT_EQ(m.device_fault_flags, 2U);
    EXPECT_TRUE(validate(m).ok());
    m.channel(LightChannel::kCoax).temperature_0p1c = 100;    // input, away from the rest
    m.channel(LightChannel::kCoax).intensity_permille = 100;  // holding 100: no clash with input 100
    EXPECT_TRUE(validate(m).ok());
}

TEST(modbus_RegisterMap, OutOfRangeAddressesAreRefusedNamingTheField) {
    RegisterMap m = default_map();
    m.channel(LightChannel::kLine).strobe_width_us = 0xFFFE;  // 0xFFFE, 0xFFFF
    EXPECT_TRUE(validate(m).ok());
    m.channel(LightChannel::kLine).strobe_width_us = 0xFFFF;  // low word would be 0x10000
    auto r = validate(m);
    EXPECT_TRUE(fails_with(r, ErrorCode::kFieldOutOfRange, "RegisterMap.line.strobe_width_us"));
    EXPECT_EQ(r.error().offset, 0xFFFFU);

    m = default_map();
    m.watchdog_timeout_ms = 0xFFFF;
    EXPECT_TRUE(validate(m).ok());
    m.watchdog_timeout_ms = 0x10000;
    EXPECT_TRUE(fails_with(validate(m), ErrorCode::kFieldOutOfRange, "RegisterMap.watchdog_timeout_ms"));

    m = default_map();
    m.channel(LightChannel::kPhoto).fault_flags = 0xFFFFFFFFU;
    EXPECT_TRUE(fails_with(validate(m), ErrorCode::kFieldOutOfRange, "RegisterMap.photo.fault_flags"));
    m = default_map();
    m.channel(LightChannel::kCoax).enable = 65536;
    EXPECT_TRUE(fails_with(validate(m), ErrorCode::kFieldOutOfRange, "RegisterMap.coax.enable"));
}

TEST(modbus_RegisterMap, RandomSpreadMapsValidateAndShuffledCollisionsDoNot) {
    std::mt19937 rng(485);
    for (int i = 0; i < 500; ++i) {
        // Spread every field over its own 4-address slot: always valid.
        RegisterMap m;
        std::uint32_t slot[3] = {0, 0, 0};
        const std::uint32_t base = rng() % 1000;
        auto next = [&](int table) { return base + 4 * slot[table]++; };
        for (ChannelAddresses& a : m.channels) {
            a.enable = next(0);
            a.intensity_permille = next(1);
            a.strobe_mode = next(1);
            a.strobe_width_us = next(1);
            a.max_duty_permille = next(1);
            a.temperature_0p1c = next(2);
            a.fault_flags = next(2);
        }
        m.watchdog_timeout_ms = next(1);
        m.watchdog_feed = next(1);
        m.device_id = next(2);
        m.firmware_version = next(2);
        m.device_fault_flags = next(2);
        ASSERT_TRUE(validate(m).ok());
        // Copy one holding address onto another holding field: refused.
        m.channel(LightChannel::kLine).max_duty_permille = m.channel(LightChannel::kCoax).strobe_mode;
        EXPECT_TRUE(fails_with(validate(m), ErrorCode::kInconsistent, "RegisterMap.line.max_duty_permille"));
    }
}

}  // namespace
}  // namespace emask::protocol::modbus
