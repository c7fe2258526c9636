// Master plans (hand-written register block goldens from
// docs/protocol-modbus.md), decode of read blocks, the server's decode of
// written values, read checks and the request PDU codec.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <vector>

#include "emask/protocol/modbus/requests.hpp"
#include "test_util.hpp"

namespace emask::protocol::modbus {
namespace {

using test::fails_with;

ModbusWrite write(ModbusFunction f, std::uint16_t address, std::initializer_list<std::uint16_t> values) {
    ModbusWrite w;
    w.function = f;
    w.address = address;
    w.count = static_cast<std::uint16_t>(values.size());
    std::copy(values.begin(), values.end(), w.values.begin());
    return w;
}

void expect_plan(const Result<WritePlan>& plan, std::initializer_list<ModbusWrite> expected) {
    ASSERT_TRUE(plan.ok()) << plan.error().message();
    ASSERT_EQ(plan->count, expected.size());
    std::size_t i = 0;
    for (const ModbusWrite& w : expected) {
        EXPECT_EQ(plan->writes[i], w) << "write " << i;
        ++i;
    }
}

ChannelSettings photo_strobe() {
    ChannelSettings s;
    s.enabled = true;
    s.intensity_permille = 400;
    s.strobe_mode = StrobeMode::kTriggeredPulse;
    s.strobe_width_us = 200;
    s.max_duty_permille = 1000;
    return s;
}

// ------------------------------------------------------------------ plans ---

TEST(modbus_Plan, PhotoAt400PermilleStrobe200us) {
    // Registers first (one FC 16 over holding 7..11), then the enable coil.
    expect_plan(plan_channel_write(default_map(), LightChannel::kPhoto, photo_strobe()),
                {write(ModbusFunction::kWriteMultipleRegisters, 7, {400, 1, 0x0000, 0x00C8, 1000}),
                 write(ModbusFunction::kWriteSingleCoil, 1, {1})});
}

TEST(modbus_Plan, DisablingWritesTheCoilFirst) {
    ChannelSettings s = photo_strobe();
    s.enabled = false;
    s.strobe_width_us = 1'000'000;
    expect_plan(plan_channel_write(default_map(), LightChannel::kLine, s),
                {write(ModbusFunction::kWriteSingleCoil, 2, {0}),
                 write(ModbusFunction::kWriteMultipleRegisters, 12, {400, 1, 0x000F, 0x4240, 1000})});
}

TEST(modbus_Plan, ReaddressedMapSplitsIntoRuns) {
    RegisterMap m = default_map();
    ChannelAddresses& a = m.channel(LightChannel::kCoax);
    a.intensity_permille = 100;
    a.strobe_mode = 101;
    a.strobe_width_us = 200;
    a.max_duty_permille = 300;
    a.enable = 40;
    ASSERT_TRUE(validate(m).ok());
    ChannelSettings s = photo_strobe();
    s.max_duty_permille = 250;
    expect_plan(plan_channel_write(m, LightChannel::kCoax, s),
                {write(ModbusFunction::kWriteMultipleRegisters, 100, {400, 1}),
                 write(ModbusFunction::kWriteMultipleRegisters, 200, {0x0000, 0x00C8}),
                 write(ModbusFunction::kWriteSingleRegister, 300, {250}),
                 write(ModbusFunction::kWriteSingleCoil, 40, {1})});
}

TEST(modbus_Plan, ChannelValueErrorsNameTheChannel) {
    ChannelSettings s = photo_strobe();
    s.intensity_permille = 1001;
    EXPECT_TRUE(fails_with(plan_channel_write(default_map(), LightChannel::kPhoto, s),
                           ErrorCode::kFieldOutOfRange, "photo.intensity_permille"));
    s = photo_strobe();
    s.strobe_width_us = 0;
    EXPECT_TRUE(fails_with(plan_channel_write(default_map(), LightChannel::kLine, s),
                           ErrorCode::kFieldOutOfRange, "line.strobe_width_us"));
    s = photo_strobe();
    s.strobe_mode = static_cast<StrobeMode>(7);
    EXPECT_TRUE(fails_with(plan_channel_write(default_map(), LightChannel::kCoax, s),
                           ErrorCode::kFieldOutOfRange, "coax.strobe_mode"));
    s = photo_strobe();
    s.max_duty_permille = 1001;
    EXPECT_TRUE(fails_with(plan_channel_write(default_map(), LightChannel::kCoax, s),
                           ErrorCode::kFieldOutOfRange, "coax.max_duty_permille"));
    RegisterMap bad = default_map();
    bad.watchdog_feed = 0;
    EXPECT_TRUE(fails_with(plan_channel_write(bad, LightChannel::kCoax, photo_strobe()),
                           ErrorCode::kInconsistent, "RegisterMap.watchdog_feed"));
}

TEST(modbus_Plan, WatchdogAndAllOff) {
    expect_plan(plan_watchdog_timeout(default_map(), 500),
                {write(ModbusFunction::kWriteSingleRegister, 0, {500})});
    expect_plan(plan_watchdog_timeout(default_map(), 0),
                {write(ModbusFunction::kWriteSingleRegister, 0, {0})});
    EXPECT_TRUE(fails_with(plan_watchdog_timeout(default_map(), 9), ErrorCode::kFieldOutOfRange,
                           "watchdog_timeout_ms"));
    expect_plan(plan_watchdog_feed(default_map(), 42),
                {write(ModbusFunction::kWriteSingleRegister, 1, {42})});
    expect_plan(plan_all_off(default_map()), {write(ModbusFunction::kWriteMultipleCoils, 0, {0, 0, 0})});
    RegisterMap m = default_map();
    m.channel(LightChannel::kLine).enable = 10;
    expect_plan(plan_all_off(m), {write(ModbusFunction::kWriteMultipleCoils, 0, {0, 0}),
                                  write(ModbusFunction::kWriteSingleCoil, 10, {0})});
    m.channel(LightChannel::kPhoto).enable = 20;
    expect_plan(plan_all_off(m), {write(ModbusFunction::kWriteSingleCoil, 0, {0}),
                                  write(ModbusFunction::kWriteSingleCoil, 10, {0}),
                                  write(ModbusFunction::kWriteSingleCoil, 20, {0})});
}

TEST(modbus_Plan, Reads) {
    auto status = plan_status_read(default_map());
    ASSERT_TRUE(status.ok());
    ASSERT_EQ(status->count, 1U);
    EXPECT_EQ(status->reads[0], (ModbusRead{ModbusFunction::kReadInputRegisters, 0, 9}));
    auto settings = plan_settings_read(default_map());
    ASSERT_TRUE(settings.ok());
    ASSERT_EQ(settings->count, 2U);
    EXPECT_EQ(settings->reads[0], (ModbusRead{ModbusFunction::kReadCoils, 0, 3}));
    EXPECT_EQ(settings->reads[1], (ModbusRead{ModbusFunction::kReadHoldingRegisters, 0, 17}));
    RegisterMap m = default_map();
    m.channel(LightChannel::kLine).fault_flags = 500;
    auto split = plan_status_read(m);
    ASSERT_TRUE(split.ok());
    ASSERT_EQ(split->count, 2U);
    EXPECT_EQ(split->reads[0], (ModbusRead{ModbusFunction::kReadInputRegisters, 0, 8}));
    EXPECT_EQ(split->reads[1], (ModbusRead{ModbusFunction::kReadInputRegisters, 500, 1}));
    for (const ModbusRead& r : split->view()) EXPECT_LE(r.count, kMaxReadRegisters);
}

// ---------------------------------------------------------- block decode ---

TEST(modbus_Blocks, DecodeStatusGolden) {
    const std::uint16_t input[9] = {0x4C43, 0x0102, 0x0002, 0x00FA, 0x0000, 0x0190, 0x0001, 0xFF9C, 0x0006};
    const RegisterBlock blocks[] = {{ModbusTable::kInputRegister, 0, input}};
    auto status = decode_status(default_map(), blocks);
    ASSERT_TRUE(status.ok()) << status.error().message();
    EXPECT_EQ(status->device_id, kEmaskLightDeviceId);
    EXPECT_EQ(status->firmware, (FirmwareVersion{1, 2}));
    EXPECT_TRUE(status->device_faults.watchdog_expired);
    EXPECT_EQ(status->channel(LightChannel::kCoax).temperature_0p1c, 250);
    EXPECT_FALSE(status->channel(LightChannel::kCoax).faults.any());
    EXPECT_EQ(status->channel(LightChannel::kPhoto).temperature_0p1c, 400);
    EXPECT_TRUE(status->channel(LightChannel::kPhoto).faults.over_temperature);
    EXPECT_EQ(status->channel(LightChannel::kLine).temperature_0p1c, -100);
    EXPECT_TRUE(status->channel(LightChannel::kLine).faults.led_open);
    EXPECT_TRUE(status->channel(LightChannel::kLine).faults.led_short);
}

TEST(modbus_Blocks, DecodeStatusErrors) {
    EXPECT_TRUE(fails_with(decode_status(default_map(), {}), ErrorCode::kWrongLength,
                           "RegisterMap.coax.temperature_0p1c"));
    const std::uint16_t eight[8] = {0x4C43, 0x0102, 0, 0x00FA, 0, 0x0190, 0, 0xFF9C};
    const RegisterBlock short_block[] = {{ModbusTable::kInputRegister, 0, eight}};
    auto r = decode_status(default_map(), short_block);
    EXPECT_TRUE(fails_with(r, ErrorCode::kWrongLength, "RegisterMap.line.fault_flags"));
    EXPECT_EQ(r.error().offset, 8U);
    const RegisterBlock wrong_table[] = {{ModbusTable::kHoldingRegister, 0, eight}};
    EXPECT_FALSE(decode_status(default_map(), wrong_table).ok());
    const std::uint16_t broken[9] = {0x4C43, 0x0102, 0, 0x8000, 0, 0x0190, 0, 0xFF9C, 0};
    const RegisterBlock sensor[] = {{ModbusTable::kInputRegister, 0, broken}};
    EXPECT_TRUE(fails_with(decode_status(default_map(), sensor), ErrorCode::kFieldOutOfRange,
                           "coax.temperature_0p1c"));
    // Blocks may be split anywhere.
    const std::uint16_t a[4] = {0x4C43, 0x0102, 0, 0x00FA};
    const std::uint16_t b[5] = {0, 0x0190, 0, 0xFF9C, 0};
    const RegisterBlock split[] = {{ModbusTable::kInputRegister, 4, b}, {ModbusTable::kInputRegister, 0, a}};
    EXPECT_TRUE(decode_status(default_map(), split).ok());
}

TEST(modbus_Blocks, DecodeSettingsGolden) {
    const std::uint16_t coils[3] = {1, 0, 1};
    const std::uint16_t holding[17] = {500,  7,                        // watchdog
                                       1000, 0, 0x0000, 0x0064, 1000,  // coax: continuous, 100 us
                                       400,  1, 0x0000, 0x00C8, 800,   // photo: pulse, 200 us
                                       0,    2, 0x000F, 0x4240, 500};  // line: gated, 1 s
    const RegisterBlock blocks[] = {{ModbusTable::kCoil, 0, coils},
                                    {ModbusTable::kHoldingRegister, 0, holding}};
    auto s = decode_settings(default_map(), blocks);
    ASSERT_TRUE(s.ok()) << s.error().message();
    EXPECT_EQ(s->watchdog_timeout_ms, 500);
    EXPECT_EQ(s->watchdog_feed, 7);
    EXPECT_EQ(s->channel(LightChannel::kCoax),
              (ChannelSettings{true, 1000, StrobeMode::kContinuous, 100, 1000}));
    EXPECT_EQ(s->channel(LightChannel::kPhoto),
              (ChannelSettings{false, 400, StrobeMode::kTriggeredPulse, 200, 800}));
    EXPECT_EQ(s->channel(LightChannel::kLine),
              (ChannelSettings{true, 0, StrobeMode::kGated, 1'000'000, 500}));

    const std::uint16_t bad_coil[3] = {1, 2, 1};
    const RegisterBlock coil_blocks[] = {{ModbusTable::kCoil, 0, bad_coil},
                                         {ModbusTable::kHoldingRegister, 0, holding}};
    EXPECT_TRUE(
        fails_with(decode_settings(default_map(), coil_blocks), ErrorCode::kFieldOutOfRange, "photo.enable"));
    std::uint16_t bad_width[17];
    std::copy(std::begin(holding), std::end(holding), bad_width);
    bad_width[9] = 0x0010;  // photo width 0x001000C8 > 1 s
    const RegisterBlock width_blocks[] = {{ModbusTable::kCoil, 0, coils},
                                          {ModbusTable::kHoldingRegister, 0, bad_width}};
    EXPECT_TRUE(fails_with(decode_settings(default_map(), width_blocks), ErrorCode::kFieldOutOfRange,
                           "photo.strobe_width_us"));
}

ControllerSettings random_settings(std::mt19937& rng) {
    ControllerSettings s;
    for (ChannelSettings& c : s.channels) {
        c.enabled = rng() % 2;
        c.intensity_permille = static_cast<std::uint16_t>(rng() % 1001);
        c.strobe_mode = static_cast<StrobeMode>(rng() % 3);
        c.strobe_width_us = 1 + rng() % 1'000'000;
        c.max_duty_permille = static_cast<std::uint16_t>(rng() % 1001);
    }
    s.watchdog_timeout_ms = (rng() % 4 == 0) ? 0 : static_cast<std::uint16_t>(10 + rng() % 59991);
    s.watchdog_feed = static_cast<std::uint16_t>(rng());
    return s;
}

// Lays register values out as per-table blocks starting at 0, as a server's
// libmodbus mapping would hold them.
struct Image {
    std::map<ModbusTable, std::vector<std::uint16_t>> tables;
    template <typename Values>
    explicit Image(const Values& values) {
        for (const RegisterValue& v : values) {
            auto& t = tables[v.table];
            if (t.size() <= v.address) t.resize(v.address + 1U, 0);
            t[v.address] = v.value;
        }
    }
    std::vector<RegisterBlock> blocks() const {
        std::vector<RegisterBlock> out;
        for (const auto& [table, values] : tables) out.push_back({table, 0, values});
        return out;
    }
};

TEST(modbus_Blocks, RandomSettingsAndStatusRoundTrip) {
    std::mt19937 rng(1000);
    for (int i = 0; i < 1000; ++i) {
        const ControllerSettings s = random_settings(rng);
        auto values = encode_settings(default_map(), s);
        ASSERT_TRUE(values.ok());
        const Image image(*values);
        const auto blocks = image.blocks();
        auto back = decode_settings(default_map(), blocks);
        ASSERT_TRUE(back.ok()) << back.error().message();
        EXPECT_EQ(*back, s);

        ControllerStatus st;
        st.device_id = static_cast<std::uint16_t>(rng());
        st.firmware = {static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng())};
        st.device_faults = decode_device_faults(static_cast<std::uint16_t>(rng()));
        for (ChannelStatus& c : st.channels) {
            c.temperature_0p1c = static_cast<std::int16_t>(-550 + static_cast<int>(rng() % 2051));
            c.faults = decode_channel_faults(static_cast<std::uint16_t>(rng()));
        }
        auto status_values = encode_status(default_map(), st);
        ASSERT_TRUE(status_values.ok());
        const Image status_image(*status_values);
        const auto status_blocks = status_image.blocks();
        auto status_back = decode_status(default_map(), status_blocks);
        ASSERT_TRUE(status_back.ok());
        EXPECT_EQ(*status_back, st);
    }
}

TEST(modbus_Blocks, EncodeRefusesOutOfRangeValues) {
    ControllerSettings s;
    s.channel(LightChannel::kLine).intensity_permille = 1001;
    EXPECT_TRUE(fails_with(encode_settings(default_map(), s), ErrorCode::kFieldOutOfRange,
                           "line.intensity_permille"));
    ControllerStatus st;
    st.channel(LightChannel::kPhoto).temperature_0p1c = 1501;
    EXPECT_TRUE(
        fails_with(encode_status(default_map(), st), ErrorCode::kFieldOutOfRange, "photo.temperature_0p1c"));
}

// ----------------------------------------------------------- server side ---

TEST(modbus_Server, ApplyWriteOfAWholeChannel) {
    const ControllerSettings before;
    const std::uint16_t values[5] = {400, 1, 0x0000, 0x00C8, 1000};
    auto after = apply_write(default_map(), before, ModbusFunction::kWriteMultipleRegisters, 7, values);
    ASSERT_TRUE(after.ok()) << after.error().message();
    EXPECT_EQ(after->channel(LightChannel::kPhoto),
              (ChannelSettings{false, 400, StrobeMode::kTriggeredPulse, 200, 1000}));
    EXPECT_EQ(after->channel(LightChannel::kCoax), before.channel(LightChannel::kCoax));
    const std::uint16_t on[1] = {1};
    auto lit = apply_write(default_map(), *after, ModbusFunction::kWriteSingleCoil, 1, on);
    ASSERT_TRUE(lit.ok());
    EXPECT_TRUE(lit->channel(LightChannel::kPhoto).enabled);
    const std::uint16_t three[3] = {1, 1, 0};
    auto coils = apply_write(default_map(), before, ModbusFunction::kWriteMultipleCoils, 0, three);
    ASSERT_TRUE(coils.ok());
    EXPECT_TRUE(coils->channel(LightChannel::kCoax).enabled);
    EXPECT_TRUE(coils->channel(LightChannel::kPhoto).enabled);
    EXPECT_FALSE(coils->channel(LightChannel::kLine).enabled);
    const std::uint16_t feed[1] = {0xBEEF};
    EXPECT_EQ(
        apply_write(default_map(), before, ModbusFunction::kWriteSingleRegister, 1, feed)->watchdog_feed,
        0xBEEF);
}

TEST(modbus_Server, ApplyWriteRangeErrorsAndExceptions) {
    const ControllerSettings before;
    const auto exception = [](const auto& r) { return exception_for(r.error()); };

    const std::uint16_t too_bright[5] = {1001, 1, 0, 200, 1000};
    auto r = apply_write(default_map(), before, ModbusFunction::kWriteMultipleRegisters, 7, too_bright);
    EXPECT_TRUE(fails_with(r, ErrorCode::kFieldOutOfRange, "photo.intensity_permille"));
    EXPECT_EQ(r.error().offset, 7U);
    EXPECT_EQ(exception(r), ModbusException::kIllegalDataValue);

    const std::uint16_t bad_mode[1] = {3};
    r = apply_write(default_map(), before, ModbusFunction::kWriteSingleRegister, 13, bad_mode);
    EXPECT_TRUE(fails_with(r, ErrorCode::kFieldOutOfRange, "line.strobe_mode"));

    const std::uint16_t width_zero[2] = {0, 0};
    EXPECT_TRUE(
        fails_with(apply_write(default_map(), before, ModbusFunction::kWriteMultipleRegisters, 4, width_zero),
                   ErrorCode::kFieldOutOfRange, "coax.strobe_width_us"));

    const std::uint16_t half[1] = {0};
    r = apply_write(default_map(), before, ModbusFunction::kWriteSingleRegister, 9,
                    half);  // photo width high word
    EXPECT_TRUE(fails_with(r, ErrorCode::kInconsistent, "RegisterMap.photo.strobe_width_us"));
    EXPECT_EQ(exception(r), ModbusException::kIllegalDataAddress);
    const std::uint16_t three[3] = {400, 1, 0};
    EXPECT_TRUE(
        fails_with(apply_write(default_map(), before, ModbusFunction::kWriteMultipleRegisters, 7, three),
                   ErrorCode::kInconsistent, "RegisterMap.photo.strobe_width_us"));

    r = apply_write(default_map(), before, ModbusFunction::kWriteSingleRegister, 17, half);
    EXPECT_TRUE(fails_with(r, ErrorCode::kInconsistent, "ModbusRequest.address"));
    EXPECT_EQ(r.error().offset, 17U);
    EXPECT_EQ(exception(r), ModbusException::kIllegalDataAddress);
    const std::uint16_t eighteen[18] = {};
    r = apply_write(default_map(), before, ModbusFunction::kWriteMultipleRegisters, 0, eighteen);
    EXPECT_TRUE(fails_with(r, ErrorCode::kInconsistent, "ModbusRequest.address"));
    EXPECT_EQ(r.error().offset, 17U);

    const std::uint16_t two_coil[1] = {2};
    EXPECT_TRUE(fails_with(apply_write(default_map(), before, ModbusFunction::kWriteSingleCoil, 0, two_coil),
                           ErrorCode::kFieldOutOfRange, "coax.enable"));

    r = apply_write(default_map(), before, ModbusFunction::kReadHoldingRegisters, 0, half);
    EXPECT_TRUE(fails_with(r, ErrorCode::kUnknownOpcode, "ModbusRequest.function"));
    EXPECT_EQ(exception(r), ModbusException::kIllegalFunction);
    EXPECT_TRUE(
        fails_with(apply_write(default_map(), before, ModbusFunction::kReadWriteMultipleRegisters, 0, half),
                   ErrorCode::kUnknownOpcode, "ModbusRequest.function"));

    std::vector<std::uint16_t> many(kMaxWriteRegisters + 1, 0);
    r = apply_write(default_map(), before, ModbusFunction::kWriteMultipleRegisters, 0, many);
    EXPECT_TRUE(fails_with(r, ErrorCode::kWrongLength, "ModbusRequest.count"));
    EXPECT_EQ(exception(r), ModbusException::kIllegalDataValue);
    EXPECT_TRUE(fails_with(apply_write(default_map(), before, ModbusFunction::kWriteMultipleRegisters, 0, {}),
                           ErrorCode::kWrongLength, "ModbusRequest.count"));
    const std::uint16_t pair[2] = {0, 0};
    EXPECT_TRUE(fails_with(apply_write(default_map(), before, ModbusFunction::kWriteSingleRegister, 0, pair),
                           ErrorCode::kWrongLength, "ModbusRequest.count"));
    EXPECT_TRUE(
        fails_with(apply_write(default_map(), before, ModbusFunction::kWriteMultipleRegisters, 0xFFFF, pair),
                   ErrorCode::kInconsistent, "ModbusRequest.address"));

    const std::uint16_t wd[1] = {5};
    EXPECT_TRUE(fails_with(apply_write(default_map(), before, ModbusFunction::kWriteSingleRegister, 0, wd),
                           ErrorCode::kFieldOutOfRange, "watchdog_timeout_ms"));
}

TEST(modbus_Server, WriteLimitBoundsOnAWideMap) {
    // Fields far apart so that a 123-register write can cover only mapped ones
    // is impossible; the count check comes first, so test it at the limit.
    const ControllerSettings before;
    std::vector<std::uint16_t> limit(kMaxWriteRegisters, 0);
    auto r = apply_write(default_map(), before, ModbusFunction::kWriteMultipleRegisters, 0, limit);
    EXPECT_TRUE(fails_with(r, ErrorCode::kInconsistent, "ModbusRequest.address"))
        << "123 passes the count check";
    std::vector<std::uint16_t> coil_limit(kMaxWriteBits, 0);
    EXPECT_TRUE(
        fails_with(apply_write(default_map(), before, ModbusFunction::kWriteMultipleCoils, 0, coil_limit),
                   ErrorCode::kInconsistent, "ModbusRequest.address"));
    coil_limit.push_back(0);
    EXPECT_TRUE(
        fails_with(apply_write(default_map(), before, ModbusFunction::kWriteMultipleCoils, 0, coil_limit),
                   ErrorCode::kWrongLength, "ModbusRequest.count"));
}

TEST(modbus_Server, PlansApplyCleanlyOnTheServer) {
    std::mt19937 rng(7);
    for (int i = 0; i < 300; ++i) {
        ControllerSettings server;
        const ControllerSettings wanted = random_settings(rng);
        for (LightChannel c : kAllLightChannels) {
            auto plan = plan_channel_write(default_map(), c, wanted.channel(c));
            ASSERT_TRUE(plan.ok());
            for (const ModbusWrite& w : plan->view()) {
                auto next = apply_write(default_map(), server, w.function, w.address, w.view());
                ASSERT_TRUE(next.ok()) << next.error().message();
                server = *next;
            }
        }
        for (LightChannel c : kAllLightChannels) EXPECT_EQ(server.channel(c), wanted.channel(c));
    }
}

TEST(modbus_Server, CheckRead) {
    EXPECT_EQ(*check_read(default_map(), ModbusFunction::kReadHoldingRegisters, 0, 17),
              ModbusTable::kHoldingRegister);
    EXPECT_EQ(*check_read(default_map(), ModbusFunction::kReadInputRegisters, 0, 9),
              ModbusTable::kInputRegister);
    EXPECT_EQ(*check_read(default_map(), ModbusFunction::kReadCoils, 0, 3), ModbusTable::kCoil);
    EXPECT_TRUE(check_read(default_map(), ModbusFunction::kReadHoldingRegisters, 4, 1).ok())
        << "half a u32 may be read";
    auto r = check_read(default_map(), ModbusFunction::kReadHoldingRegisters, 0, 18);
    EXPECT_TRUE(fails_with(r, ErrorCode::kInconsistent, "ModbusRequest.address"));
    EXPECT_EQ(r.error().offset, 17U);
    EXPECT_TRUE(fails_with(check_read(default_map(), ModbusFunction::kReadInputRegisters, 0, 125),
                           ErrorCode::kInconsistent, "ModbusRequest.address"));
    EXPECT_TRUE(fails_with(check_read(default_map(), ModbusFunction::kReadInputRegisters, 0, 126),
                           ErrorCode::kWrongLength, "ModbusRequest.count"));
    EXPECT_TRUE(fails_with(check_read(default_map(), ModbusFunction::kReadCoils, 0, 2000),
                           ErrorCode::kInconsistent, "ModbusRequest.address"));
    EXPECT_TRUE(fails_with(check_read(default_map(), ModbusFunction::kReadCoils, 0, 2001),
                           ErrorCode::kWrongLength, "ModbusRequest.count"));
    EXPECT_TRUE(fails_with(check_read(default_map(), ModbusFunction::kReadCoils, 0, 0),
                           ErrorCode::kWrongLength, "ModbusRequest.count"));
    EXPECT_TRUE(fails_with(check_read(default_map(), ModbusFunction::kReadDiscreteInputs, 0, 1),
                           ErrorCode::kInconsistent, "ModbusRequest.address"));
    EXPECT_TRUE(fails_with(check_read(default_map(), ModbusFunction::kReadWriteMultipleRegisters, 0, 1),
                           ErrorCode::kUnknownOpcode, "ModbusRequest.function"));
    EXPECT_TRUE(fails_with(check_read(default_map(), ModbusFunction::kReadInputRegisters, 0xFFFF, 2),
                           ErrorCode::kInconsistent, "ModbusRequest.address"));
}

// -------------------------------------------------------------------- PDU ---

struct PduCase {
    ModbusFunction function;
    std::uint16_t address;
    std::vector<std::uint16_t> values;
    std::vector<std::uint8_t> pdu;
};

TEST(modbus_Pdu, WriteGoldensBothWays) {
    const PduCase cases[] = {
        // photo block of the plan above
        {ModbusFunction::kWriteMultipleRegisters,
         7,
         {400, 1, 0x0000, 0x00C8, 1000},
         {0x10, 0x00, 0x07, 0x00, 0x05, 0x0A, 0x01, 0x90, 0x00, 0x01, 0x00, 0x00, 0x00, 0xC8, 0x03, 0xE8}},
        {ModbusFunction::kWriteSingleCoil, 1, {1}, {0x05, 0x00, 0x01, 0xFF, 0x00}},
        {ModbusFunction::kWriteSingleCoil, 2, {0}, {0x05, 0x00, 0x02, 0x00, 0x00}},
        {ModbusFunction::kWriteMultipleCoils, 0, {0, 0, 0}, {0x0F, 0x00, 0x00, 0x00, 0x03, 0x01, 0x00}},
        {ModbusFunction::kWriteMultipleCoils, 0, {1, 0, 1}, {0x0F, 0x00, 0x00, 0x00, 0x03, 0x01, 0x05}},
        {ModbusFunction::kWriteMultipleCoils,
         0x0100,
         {1, 1, 1, 1, 1, 1, 1, 1, 0, 1},
         {0x0F, 0x01, 0x00, 0x00, 0x0A, 0x02, 0xFF, 0x02}},
        {ModbusFunction::kWriteSingleRegister, 0, {500}, {0x06, 0x00, 0x00, 0x01, 0xF4}},
    };
    for (const PduCase& c : cases) {
        std::array<std::uint8_t, 260> out{};
        auto n = encode_write_pdu(c.function, c.address, c.values, out);
        ASSERT_TRUE(n.ok()) << n.error().message();
        EXPECT_EQ(std::vector<std::uint8_t>(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(*n)),
                  c.pdu);
        std::array<std::uint16_t, kMaxWriteBits> values{};
        auto decoded = decode_write_pdu(c.pdu, values);
        ASSERT_TRUE(decoded.ok()) << decoded.error().message();
        EXPECT_EQ(decoded->function, c.function);
        EXPECT_EQ(decoded->address, c.address);
        ASSERT_EQ(decoded->count, c.values.size());
        EXPECT_EQ(std::vector<std::uint16_t>(values.begin(), values.begin() + decoded->count), c.values);
    }
}

TEST(modbus_Pdu, ReadGoldensBothWays) {
    const std::pair<ReadRequest, std::vector<std::uint8_t>> cases[] = {
        {{ModbusFunction::kReadInputRegisters, 0, 9}, {0x04, 0x00, 0x00, 0x00, 0x09}},
        {{ModbusFunction::kReadHoldingRegisters, 0, 17}, {0x03, 0x00, 0x00, 0x00, 0x11}},
        {{ModbusFunction::kReadCoils, 0, 3}, {0x01, 0x00, 0x00, 0x00, 0x03}},
        {{ModbusFunction::kReadInputRegisters, 0x1234, 125}, {0x04, 0x12, 0x34, 0x00, 0x7D}},
        {{ModbusFunction::kReadDiscreteInputs, 0, 2000}, {0x02, 0x00, 0x00, 0x07, 0xD0}},
    };
    for (const auto& [request, pdu] : cases) {
        std::array<std::uint8_t, 5> out{};
        auto n = encode_read_pdu(request, out);
        ASSERT_TRUE(n.ok());
        EXPECT_EQ(std::vector<std::uint8_t>(out.begin(), out.end()), pdu);
        auto decoded = decode_read_pdu(pdu);
        ASSERT_TRUE(decoded.ok());
        EXPECT_EQ(*decoded, request);
    }
}

TEST(modbus_Pdu, DecodeBounds) {
    std::array<std::uint16_t, kMaxWriteBits> v{};
    auto w = [&](std::vector<std::uint8_t> pdu) { return decode_write_pdu(pdu, v); };
    auto rd = [](std::vector<std::uint8_t> pdu) { return decode_read_pdu(pdu); };
    EXPECT_TRUE(fails_with(w({}), ErrorCode::kWrongLength, "ModbusPdu"));
    EXPECT_TRUE(fails_with(w({0x05, 0x00, 0x01, 0xFF}), ErrorCode::kWrongLength, "ModbusPdu"));
    EXPECT_TRUE(fails_with(w({0x05, 0x00, 0x01, 0xFF, 0x00, 0x00}), ErrorCode::kWrongLength, "ModbusPdu"));
    EXPECT_TRUE(
        fails_with(w({0x05, 0x00, 0x01, 0x12, 0x34}), ErrorCode::kFieldOutOfRange, "ModbusPdu.coil_value"));
    EXPECT_TRUE(
        fails_with(w({0x05, 0x00, 0x01, 0x00, 0x01}), ErrorCode::kFieldOutOfRange, "ModbusPdu.coil_value"));
    EXPECT_TRUE(fails_with(w({0x17, 0, 0, 0, 1, 0, 0, 0, 1, 2, 0, 0}), ErrorCode::kUnknownOpcode,
                           "ModbusPdu.function"));
    EXPECT_TRUE(fails_with(w({0x03, 0, 0, 0, 1}), ErrorCode::kUnknownOpcode, "ModbusPdu.function"));
    // FC 16: quantity 0 / 124, byte count and length mismatches
    EXPECT_TRUE(fails_with(w({0x10, 0, 0, 0, 0, 0}), ErrorCode::kWrongLength, "ModbusPdu.quantity"));
    EXPECT_TRUE(fails_with(w({0x10, 0, 0, 0, 124, 248}), ErrorCode::kWrongLength, "ModbusPdu.quantity"));
    EXPECT_TRUE(
        fails_with(w({0x10, 0, 0, 0, 1, 3, 0, 1, 2}), ErrorCode::kInconsistent, "ModbusPdu.byte_count"));
    EXPECT_TRUE(fails_with(w({0x10, 0, 0, 0, 1, 2, 0}), ErrorCode::kWrongLength, "ModbusPdu"));
    EXPECT_TRUE(fails_with(w({0x10, 0, 0, 0, 1, 2, 0, 1, 9}), ErrorCode::kWrongLength, "ModbusPdu"));
    EXPECT_TRUE(fails_with(w({0x10, 0xFF, 0xFF, 0, 2, 4, 0, 1, 0, 2}), ErrorCode::kInconsistent,
                           "ModbusPdu.address"));
    EXPECT_TRUE(w({0x10, 0xFF, 0xFF, 0, 1, 2, 0, 1}).ok());
    // FC 15: padding bits past the quantity must be 0
    EXPECT_TRUE(fails_with(w({0x0F, 0, 0, 0, 3, 1, 0x09}), ErrorCode::kBadMagic, "ModbusPdu.padding"));
    EXPECT_TRUE(w({0x0F, 0, 0, 0, 8, 1, 0xFF}).ok());
    EXPECT_TRUE(fails_with(w({0x0F, 0, 0, 0, 9, 1, 0xFF}), ErrorCode::kInconsistent, "ModbusPdu.byte_count"));
    EXPECT_TRUE(fails_with(w({0x0F, 0, 0, 0x07, 0xB1, 0xF7}), ErrorCode::kWrongLength,
                           "ModbusPdu.quantity"));  // 1969
    // values buffer too small
    std::array<std::uint16_t, 2> two{};
    EXPECT_TRUE(
        fails_with(decode_write_pdu(std::vector<std::uint8_t>{0x10, 0, 0, 0, 3, 6, 0, 1, 0, 2, 0, 3}, two),
                   ErrorCode::kWrongLength, "ModbusPdu.quantity"));
    // reads
    EXPECT_TRUE(fails_with(rd({0x04, 0, 0, 0}), ErrorCode::kWrongLength, "ModbusPdu"));
    EXPECT_TRUE(fails_with(rd({0x04, 0, 0, 0, 0}), ErrorCode::kWrongLength, "ModbusPdu.quantity"));
    EXPECT_TRUE(fails_with(rd({0x04, 0, 0, 0, 126}), ErrorCode::kWrongLength, "ModbusPdu.quantity"));
    EXPECT_TRUE(fails_with(rd({0x01, 0, 0, 0x07, 0xD1}), ErrorCode::kWrongLength, "ModbusPdu.quantity"));
    EXPECT_TRUE(fails_with(rd({0x17, 0, 0, 0, 1}), ErrorCode::kUnknownOpcode, "ModbusPdu.function"));
    EXPECT_TRUE(fails_with(rd({0x03, 0xFF, 0xFF, 0, 2}), ErrorCode::kInconsistent, "ModbusPdu.address"));
    EXPECT_TRUE(rd({0x03, 0xFF, 0xFF, 0, 1}).ok());
}

TEST(modbus_Pdu, EncodeBounds) {
    std::array<std::uint8_t, 300> out{};
    const std::uint16_t two[2] = {1, 2};
    const std::uint16_t bad_coil[1] = {2};
    EXPECT_TRUE(fails_with(encode_write_pdu(ModbusFunction::kWriteSingleRegister, 0, two, out),
                           ErrorCode::kWrongLength, "ModbusPdu.quantity"));
    EXPECT_TRUE(fails_with(encode_write_pdu(ModbusFunction::kWriteSingleCoil, 0, bad_coil, out),
                           ErrorCode::kFieldOutOfRange, "ModbusPdu.coil_value"));
    EXPECT_TRUE(fails_with(encode_write_pdu(ModbusFunction::kWriteMultipleCoils, 0, bad_coil, out),
                           ErrorCode::kFieldOutOfRange, "ModbusPdu.coil_value"));
    EXPECT_TRUE(fails_with(encode_write_pdu(ModbusFunction::kReadCoils, 0, two, out),
                           ErrorCode::kUnknownOpcode, "ModbusPdu.function"));
    EXPECT_TRUE(fails_with(encode_write_pdu(ModbusFunction::kWriteMultipleRegisters, 0xFFFF, two, out),
                           ErrorCode::kInconsistent, "ModbusPdu.address"));
    std::array<std::uint8_t, 9> small{};
    EXPECT_TRUE(fails_with(encode_write_pdu(ModbusFunction::kWriteMultipleRegisters, 0, two, small),
                           ErrorCode::kWrongLength, "ModbusPdu.out"));
    std::array<std::uint8_t, 10> exact{};
    EXPECT_TRUE(encode_write_pdu(ModbusFunction::kWriteMultipleRegisters, 0, two, exact).ok());
    std::vector<std::uint16_t> regs(kMaxWriteRegisters, 0);
    EXPECT_TRUE(encode_write_pdu(ModbusFunction::kWriteMultipleRegisters, 0, regs, out).ok());
    regs.push_back(0);
    EXPECT_TRUE(fails_with(encode_write_pdu(ModbusFunction::kWriteMultipleRegisters, 0, regs, out),
                           ErrorCode::kWrongLength, "ModbusPdu.quantity"));
    std::array<std::uint8_t, 4> four{};
    EXPECT_TRUE(fails_with(encode_read_pdu({ModbusFunction::kReadCoils, 0, 1}, four), ErrorCode::kWrongLength,
                           "ModbusPdu.out"));
    EXPECT_TRUE(fails_with(encode_read_pdu({ModbusFunction::kReadHoldingRegisters, 0, 126}, out),
                           ErrorCode::kWrongLength, "ModbusPdu.quantity"));
}

TEST(modbus_Pdu, RandomRoundTrips) {
    std::mt19937 rng(16);
    const ModbusFunction writes[] = {ModbusFunction::kWriteSingleCoil, ModbusFunction::kWriteSingleRegister,
                                     ModbusFunction::kWriteMultipleCoils,
                                     ModbusFunction::kWriteMultipleRegisters};
    for (int i = 0; i < 3000; ++i) {
        const ModbusFunction f = writes[rng() % 4];
        const bool coils = f == ModbusFunction::kWriteSingleCoil || f == ModbusFunction::kWriteMultipleCoils;
        const bool single =
            f == ModbusFunction::kWriteSingleCoil || f == ModbusFunction::kWriteSingleRegister;
        const std::size_t n = single ? 1 : 1 + rng() % (coils ? kMaxWriteBits : kMaxWriteRegisters);
        const auto address = static_cast<std::uint16_t>(rng() % (0x10000 - n));
        std::vector<std::uint16_t> values(n);
        for (auto& v : values) v = static_cast<std::uint16_t>(coils ? rng() % 2 : rng());
        std::array<std::uint8_t, 300> out{};
        auto len = encode_write_pdu(f, address, values, out);
        ASSERT_TRUE(len.ok()) << len.error().message();
        std::array<std::uint16_t, kMaxWriteBits> back{};
        auto decoded = decode_write_pdu(ByteSpan(out.data(), *len), back);
        ASSERT_TRUE(decoded.ok()) << decoded.error().message();
        EXPECT_EQ(decoded->function, f);
        EXPECT_EQ(decoded->address, address);
        ASSERT_EQ(decoded->count, n);
        EXPECT_TRUE(std::equal(values.begin(), values.end(), back.begin()));
    }
}

}  // namespace
}  // namespace emask::protocol::modbus
