// COB-IDs, NMT, heartbeat / boot-up, SYNC and EMCY: hand-written golden frames
// from docs/protocol-canopen.md in both directions, field bounds, round trips.
#include <gtest/gtest.h>

#include <random>

#include "emask/protocol/canopen/cob_id.hpp"
#include "emask/protocol/canopen/emcy.hpp"
#include "emask/protocol/canopen/nmt.hpp"
#include "emask/protocol/canopen/sync.hpp"
#include "test_util.hpp"

namespace emask::protocol::canopen {
namespace {

using test::fails_with;
using test::frame;

// ----------------------------------------------------------------- COB-ID ---

TEST(canopen_CobId, DecodesThePredefinedConnectionSet) {
    struct Case {
        std::uint32_t id;
        CobFunction function;
        std::uint8_t node;
    };
    const Case cases[] = {
        {0x000, CobFunction::kNmt, 0},         {0x080, CobFunction::kSync, 0},
        {0x081, CobFunction::kEmcy, 1},        {0x0FF, CobFunction::kEmcy, 127},
        {0x181, CobFunction::kTpdo1, 1},       {0x1FF, CobFunction::kTpdo1, 127},
        {0x205, CobFunction::kRpdo1, 5},       {0x285, CobFunction::kTpdo2, 5},
        {0x305, CobFunction::kRpdo2, 5},       {0x385, CobFunction::kTpdo3, 5},
        {0x405, CobFunction::kRpdo3, 5},       {0x485, CobFunction::kTpdo4, 5},
        {0x505, CobFunction::kRpdo4, 5},       {0x585, CobFunction::kSdoResponse, 5},
        {0x605, CobFunction::kSdoRequest, 5},  {0x701, CobFunction::kHeartbeat, 1},
        {0x77F, CobFunction::kHeartbeat, 127},
    };
    for (const Case& c : cases) {
        auto r = decode_cob_id(c.id);
        ASSERT_TRUE(r.ok()) << std::hex << c.id;
        EXPECT_EQ(r->function, c.function) << std::hex << c.id;
        EXPECT_EQ(r->node, c.node) << std::hex << c.id;
        auto back = make_cob_id(c.function, c.node);
        ASSERT_TRUE(back.ok());
        EXPECT_EQ(*back, c.id);
    }
}

TEST(canopen_CobId, RefusesIdsOutsideTheSet) {
    for (std::uint32_t id : {0x001U, 0x07FU, 0x100U, 0x17FU, 0x180U, 0x200U, 0x580U, 0x600U, 0x680U, 0x6FFU,
                             0x700U, 0x780U, 0x7E5U, 0x7FFU, 0x800U, 0xFFFFFFFFU}) {
        EXPECT_TRUE(fails_with(decode_cob_id(id), ErrorCode::kFieldOutOfRange, "CobId")) << std::hex << id;
    }
}

TEST(canopen_CobId, NodeBoundsPerFunction) {
    EXPECT_TRUE(make_cob_id(CobFunction::kSync, 0).ok());
    EXPECT_TRUE(fails_with(make_cob_id(CobFunction::kSync, 1), ErrorCode::kFieldOutOfRange, "CobId.node"));
    EXPECT_TRUE(fails_with(make_cob_id(CobFunction::kNmt, 5), ErrorCode::kFieldOutOfRange, "CobId.node"));
    EXPECT_TRUE(fails_with(make_cob_id(CobFunction::kTpdo1, 0), ErrorCode::kFieldOutOfRange, "CobId.node"));
    EXPECT_TRUE(fails_with(make_cob_id(CobFunction::kTpdo1, 128), ErrorCode::kFieldOutOfRange, "CobId.node"));
    EXPECT_EQ(*make_cob_id(CobFunction::kHeartbeat, 1), 0x701);
    EXPECT_EQ(*make_cob_id(CobFunction::kHeartbeat, 127), 0x77F);
    EXPECT_STREQ(to_string(CobFunction::kSdoRequest), "sdo-request");
}

// -------------------------------------------------------------------- NMT ---

TEST(canopen_Nmt, GoldenBothWays) {
    struct Case {
        NmtMessage message;
        CanFrame wire;
    };
    const Case cases[] = {
        {{NmtCommand::kStart, 5}, frame(0x000, {0x01, 0x05})},
        {{NmtCommand::kStop, 0}, frame(0x000, {0x02, 0x00})},
        {{NmtCommand::kEnterPreOperational, 127}, frame(0x000, {0x80, 0x7F})},
        {{NmtCommand::kResetNode, 1}, frame(0x000, {0x81, 0x01})},
        {{NmtCommand::kResetCommunication, 0}, frame(0x000, {0x82, 0x00})},
    };
    for (const Case& c : cases) {
        auto encoded = encode_nmt(c.message);
        ASSERT_TRUE(encoded.ok());
        EXPECT_EQ(*encoded, c.wire);
        auto decoded = decode_nmt(c.wire);
        ASSERT_TRUE(decoded.ok());
        EXPECT_EQ(*decoded, c.message);
    }
}

TEST(canopen_Nmt, Bounds) {
    EXPECT_TRUE(decode_nmt(frame(0x000, {0x01, 0x7F})).ok());
    EXPECT_TRUE(fails_with(decode_nmt(frame(0x000, {0x01, 0x80})), ErrorCode::kFieldOutOfRange, "Nmt.node"));
    EXPECT_TRUE(fails_with(decode_nmt(frame(0x000, {0x03, 0x00})), ErrorCode::kUnknownOpcode, "Nmt.command"));
    EXPECT_TRUE(fails_with(decode_nmt(frame(0x000, {0x00, 0x00})), ErrorCode::kUnknownOpcode, "Nmt.command"));
    EXPECT_TRUE(fails_with(decode_nmt(frame(0x000, {0x83, 0x00})), ErrorCode::kUnknownOpcode, "Nmt.command"));
    EXPECT_TRUE(fails_with(decode_nmt(frame(0x000, {0x01})), ErrorCode::kWrongLength, "Nmt.len"));
    EXPECT_TRUE(fails_with(decode_nmt(frame(0x000, {0x01, 0x05, 0x00})), ErrorCode::kWrongLength, "Nmt.len"));
    EXPECT_TRUE(
        fails_with(decode_nmt(frame(0x001, {0x01, 0x05})), ErrorCode::kFieldOutOfRange, "Nmt.cob_id"));
    EXPECT_TRUE(fails_with(decode_nmt(frame(kCanRtrFlag, {0x01, 0x05})), ErrorCode::kFieldOutOfRange,
                           "CanFrame.can_id.rtr"));
    EXPECT_TRUE(fails_with(decode_nmt(frame(kCanEffFlag, {0x01, 0x05})), ErrorCode::kFieldOutOfRange,
                           "CanFrame.can_id.eff"));
    EXPECT_TRUE(encode_nmt({NmtCommand::kStart, 127}).ok());
    EXPECT_TRUE(fails_with(encode_nmt({NmtCommand::kStart, 128}), ErrorCode::kFieldOutOfRange, "Nmt.node"));
    EXPECT_TRUE(
        fails_with(encode_nmt({static_cast<NmtCommand>(0x7F), 1}), ErrorCode::kUnknownOpcode, "Nmt.command"));
}

// -------------------------------------------------------------- heartbeat ---

TEST(canopen_Heartbeat, GoldenBothWays) {
    struct Case {
        Heartbeat heartbeat;
        CanFrame wire;
    };
    const Case cases[] = {
        {{5, NmtState::kBootUp}, frame(0x705, {0x00})},
        {{5, NmtState::kOperational}, frame(0x705, {0x05})},
        {{1, NmtState::kStopped}, frame(0x701, {0x04})},
        {{127, NmtState::kPreOperational}, frame(0x77F, {0x7F})},
    };
    for (const Case& c : cases) {
        auto encoded = encode_heartbeat(c.heartbeat);
        ASSERT_TRUE(encoded.ok());
        EXPECT_EQ(*encoded, c.wire);
        auto decoded = decode_heartbeat(c.wire);
        ASSERT_TRUE(decoded.ok());
        EXPECT_EQ(*decoded, c.heartbeat);
    }
}

TEST(canopen_Heartbeat, Bounds) {
    EXPECT_TRUE(
        fails_with(decode_heartbeat(frame(0x700, {0x05})), ErrorCode::kFieldOutOfRange, "Heartbeat.cob_id"));
    EXPECT_TRUE(
        fails_with(decode_heartbeat(frame(0x780, {0x05})), ErrorCode::kFieldOutOfRange, "Heartbeat.cob_id"));
    EXPECT_TRUE(
        fails_with(decode_heartbeat(frame(0x605, {0x05})), ErrorCode::kFieldOutOfRange, "Heartbeat.cob_id"));
    EXPECT_TRUE(fails_with(decode_heartbeat(frame(0x705, {})), ErrorCode::kWrongLength, "Heartbeat.len"));
    EXPECT_TRUE(
        fails_with(decode_heartbeat(frame(0x705, {0x05, 0x00})), ErrorCode::kWrongLength, "Heartbeat.len"));
    EXPECT_TRUE(
        fails_with(decode_heartbeat(frame(0x705, {0x85})), ErrorCode::kFieldOutOfRange, "Heartbeat.state"));
    EXPECT_TRUE(
        fails_with(decode_heartbeat(frame(0x705, {0x01})), ErrorCode::kFieldOutOfRange, "Heartbeat.state"));
    EXPECT_TRUE(fails_with(decode_heartbeat(frame(0x705 | kCanRtrFlag, {})), ErrorCode::kFieldOutOfRange,
                           "CanFrame.can_id.rtr"));
    EXPECT_TRUE(
        fails_with(encode_heartbeat({0, NmtState::kBootUp}), ErrorCode::kFieldOutOfRange, "Heartbeat.node"));
    EXPECT_TRUE(fails_with(encode_heartbeat({128, NmtState::kBootUp}), ErrorCode::kFieldOutOfRange,
                           "Heartbeat.node"));
    EXPECT_TRUE(fails_with(encode_heartbeat({1, static_cast<NmtState>(0x06)}), ErrorCode::kFieldOutOfRange,
                           "Heartbeat.state"));
}

TEST(canopen_Heartbeat, ConsumerEntryBitsAndBounds) {
    // 0x1016:n = node << 16 | time_ms
    EXPECT_EQ(*encode_heartbeat_consumer({127, 300}), 0x007F012CU);
    EXPECT_EQ(*encode_heartbeat_consumer({0, 0}), 0U);
    EXPECT_EQ(*decode_heartbeat_consumer(0x0001FFFFU), (HeartbeatConsumer{1, 0xFFFF}));
    EXPECT_TRUE(fails_with(encode_heartbeat_consumer({128, 1}), ErrorCode::kFieldOutOfRange,
                           "HeartbeatConsumer.node"));
    EXPECT_TRUE(fails_with(decode_heartbeat_consumer(0x00800001U), ErrorCode::kFieldOutOfRange,
                           "HeartbeatConsumer.node"));
    EXPECT_TRUE(fails_with(decode_heartbeat_consumer(0x01000001U), ErrorCode::kFieldOutOfRange,
                           "HeartbeatConsumer.reserved"));
}

// ------------------------------------------------------------------- SYNC ---

TEST(canopen_Sync, GoldenBothWays) {
    struct Case {
        Sync sync;
        CanFrame wire;
    };
    const Case cases[] = {
        {Sync{}, frame(0x080, {})},
        {Sync{1}, frame(0x080, {0x01})},
        {Sync{240}, frame(0x080, {0xF0})},
    };
    for (const Case& c : cases) {
        auto encoded = encode_sync(c.sync);
        ASSERT_TRUE(encoded.ok());
        EXPECT_EQ(*encoded, c.wire);
        auto decoded = decode_sync(c.wire);
        ASSERT_TRUE(decoded.ok());
        EXPECT_EQ(*decoded, c.sync);
    }
}

TEST(canopen_Sync, Bounds) {
    EXPECT_TRUE(fails_with(decode_sync(frame(0x080, {0x00})), ErrorCode::kFieldOutOfRange, "Sync.counter"));
    EXPECT_TRUE(fails_with(decode_sync(frame(0x080, {0xF1})), ErrorCode::kFieldOutOfRange, "Sync.counter"));
    EXPECT_TRUE(fails_with(decode_sync(frame(0x080, {0x01, 0x00})), ErrorCode::kWrongLength, "Sync.len"));
    EXPECT_TRUE(fails_with(decode_sync(frame(0x081, {})), ErrorCode::kFieldOutOfRange, "Sync.cob_id"));
    EXPECT_TRUE(fails_with(decode_sync(frame(0x080 | kCanRtrFlag, {})), ErrorCode::kFieldOutOfRange,
                           "CanFrame.can_id.rtr"));
    EXPECT_TRUE(fails_with(encode_sync(Sync{0}), ErrorCode::kFieldOutOfRange, "Sync.counter"));
    EXPECT_TRUE(fails_with(encode_sync(Sync{241}), ErrorCode::kFieldOutOfRange, "Sync.counter"));
}

TEST(canopen_Sync, CounterWrapsAtTheOverflowValue) {
    EXPECT_EQ(next_sync_counter(1, 2), 2);
    EXPECT_EQ(next_sync_counter(2, 2), 1);
    EXPECT_EQ(next_sync_counter(239, 240), 240);
    EXPECT_EQ(next_sync_counter(240, 240), 1);
}

// ------------------------------------------------------------------- EMCY ---

TEST(canopen_Emcy, GoldenBothWays) {
    struct Case {
        Emcy emcy;
        CanFrame wire;
    };
    const Case cases[] = {
        {{5, emcy_code::kHeartbeatError, 0x11, {0x01, 0x02, 0x03, 0x04, 0x05}},
         frame(0x085, {0x30, 0x81, 0x11, 0x01, 0x02, 0x03, 0x04, 0x05})},
        {{127, emcy_code::kErrorReset, 0x00, {}},
         frame(0x0FF, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00})},
        {{1, 0x2310, 0x03, {0xFF, 0x00, 0x00, 0x00, 0xEE}},
         frame(0x081, {0x10, 0x23, 0x03, 0xFF, 0x00, 0x00, 0x00, 0xEE})},
    };
    for (const Case& c : cases) {
        auto encoded = encode_emcy(c.emcy);
        ASSERT_TRUE(encoded.ok());
        EXPECT_EQ(*encoded, c.wire);
        auto decoded = decode_emcy(c.wire);
        ASSERT_TRUE(decoded.ok());
        EXPECT_EQ(*decoded, c.emcy);
    }
}

TEST(canopen_Emcy, NamedCodesMatchCia301) {
    EXPECT_EQ(emcy_code::kCanOverrun, 0x8110);
    EXPECT_EQ(emcy_code::kCanErrorPassive, 0x8120);
    EXPECT_EQ(emcy_code::kHeartbeatError, 0x8130);
    EXPECT_EQ(emcy_code::kBusOffRecovered, 0x8140);
    EXPECT_EQ(emcy_code::kPdoLength, 0x8210);
    EXPECT_EQ(error_register::kGeneric, 0x01);
    EXPECT_EQ(error_register::kCommunication, 0x10);
}

TEST(canopen_Emcy, Bounds) {
    EXPECT_TRUE(fails_with(decode_emcy(frame(0x085, {0x30, 0x81, 0x11, 0, 0, 0, 0})), ErrorCode::kWrongLength,
                           "Emcy.len"));
    EXPECT_TRUE(fails_with(decode_emcy(frame(0x080, {0, 0, 0, 0, 0, 0, 0, 0})), ErrorCode::kFieldOutOfRange,
                           "Emcy.cob_id"));
    EXPECT_TRUE(fails_with(decode_emcy(frame(0x100, {0, 0, 0, 0, 0, 0, 0, 0})), ErrorCode::kFieldOutOfRange,
                           "Emcy.cob_id"));
    EXPECT_TRUE(fails_with(decode_emcy(frame(0x185, {0, 0, 0, 0, 0, 0, 0, 0})), ErrorCode::kFieldOutOfRange,
                           "Emcy.cob_id"));
    EXPECT_TRUE(fails_with(encode_emcy({0, 0, 0, {}}), ErrorCode::kFieldOutOfRange, "Emcy.node"));
    EXPECT_TRUE(fails_with(encode_emcy({128, 0, 0, {}}), ErrorCode::kFieldOutOfRange, "Emcy.node"));
}

// ------------------------------------------------------------ round trips ---

TEST(canopen_Services, RandomRoundTrips) {
    std::mt19937 rng(0xC0FFEE);
    const NmtCommand commands[] = {NmtCommand::kStart, NmtCommand::kStop, NmtCommand::kEnterPreOperational,
                                   NmtCommand::kResetNode, NmtCommand::kResetCommunication};
    const NmtState states[] = {NmtState::kBootUp, NmtState::kStopped, NmtState::kOperational,
                               NmtState::kPreOperational};
    for (int i = 0; i < 2000; ++i) {
        const NmtMessage nmt{commands[rng() % 5], static_cast<std::uint8_t>(rng() % 128)};
        EXPECT_EQ(*decode_nmt(*encode_nmt(nmt)), nmt);
        const Heartbeat hb{static_cast<std::uint8_t>(1 + rng() % 127), states[rng() % 4]};
        EXPECT_EQ(*decode_heartbeat(*encode_heartbeat(hb)), hb);
        const Sync sync = (rng() % 2) ? Sync{} : Sync{static_cast<std::uint8_t>(1 + rng() % 240)};
        EXPECT_EQ(*decode_sync(*encode_sync(sync)), sync);
        Emcy emcy{static_cast<std::uint8_t>(1 + rng() % 127),
                  static_cast<std::uint16_t>(rng()),
                  static_cast<std::uint8_t>(rng()),
                  {}};
        for (auto& b : emcy.manufacturer) b = static_cast<std::uint8_t>(rng());
        EXPECT_EQ(*decode_emcy(*encode_emcy(emcy)), emcy);
        const HeartbeatConsumer hc{static_cast<std::uint8_t>(rng() % 128), static_cast<std::uint16_t>(rng())};
        EXPECT_EQ(*decode_heartbeat_consumer(*encode_heartbeat_consumer(hc)), hc);
    }
}

}  // namespace
}  // namespace emask::protocol::canopen
