// PDO mapping entries, COB-ID words, transmission types, the emask default
// mapping payloads (hand-written goldens) and the drive setup write list,
// which is also run through SdoClient against a dictionary that enforces the
// CiA 301 / CANopenNode remap rules.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <utility>
#include <vector>

#include "emask/protocol/canopen/drive_setup.hpp"
#include "emask/protocol/canopen/objects.hpp"
#include "emask/protocol/canopen/pdo.hpp"
#include "emask/protocol/canopen/sdo_client.hpp"
#include "emask/protocol/canopen/sdo_server.hpp"
#include "test_util.hpp"

namespace emask::protocol::canopen {
namespace {

using test::fails_with;
using test::frame;

constexpr std::uint8_t kNode = 5;

// ---------------------------------------------------------------- payloads ---

TEST(canopen_Pdo, Tpdo1Golden) {
    const Tpdo1StatusPosition pdo{0x0637, 0x00012345};
    const CanFrame wire = frame(0x185, {0x37, 0x06, 0x45, 0x23, 0x01, 0x00});
    EXPECT_EQ(*encode_tpdo1(kNode, pdo), wire);
    EXPECT_EQ(*decode_tpdo1(wire, kNode), pdo);
    const Tpdo1StatusPosition negative{0x0250, -1};
    const CanFrame wire2 = frame(0x185, {0x50, 0x02, 0xFF, 0xFF, 0xFF, 0xFF});
    EXPECT_EQ(*encode_tpdo1(kNode, negative), wire2);
    EXPECT_EQ(*decode_tpdo1(wire2, kNode), negative);
}

TEST(canopen_Pdo, Tpdo2Golden) {
    const Tpdo2VelocityMode pdo{-1000, 3};
    const CanFrame wire = frame(0x285, {0x18, 0xFC, 0xFF, 0xFF, 0x03});
    EXPECT_EQ(*encode_tpdo2(kNode, pdo), wire);
    EXPECT_EQ(*decode_tpdo2(wire, kNode), pdo);
    const Tpdo2VelocityMode homing{0x7FFFFFFF, -1};
    const CanFrame wire2 = frame(0x285, {0xFF, 0xFF, 0xFF, 0x7F, 0xFF});
    EXPECT_EQ(*encode_tpdo2(kNode, homing), wire2);
    EXPECT_EQ(*decode_tpdo2(wire2, kNode), homing);
}

TEST(canopen_Pdo, Rpdo1Golden) {
    const Rpdo1ControlVelocity pdo{0x000F, 100000};
    const CanFrame wire = frame(0x205, {0x0F, 0x00, 0xA0, 0x86, 0x01, 0x00});
    EXPECT_EQ(*encode_rpdo1(kNode, pdo), wire);
    EXPECT_EQ(*decode_rpdo1(wire, kNode), pdo);
}

TEST(canopen_Pdo, Rpdo2Golden) {
    // enable operation + new set-point + change immediately, target -2^18 counts (-90 deg)
    const Rpdo2ControlPosition pdo{0x003F, -262144};
    const CanFrame wire = frame(0x305, {0x3F, 0x00, 0x00, 0x00, 0xFC, 0xFF});
    EXPECT_EQ(*encode_rpdo2(kNode, pdo), wire);
    EXPECT_EQ(*decode_rpdo2(wire, kNode), pdo);
}

TEST(canopen_Pdo, PayloadBounds) {
    EXPECT_TRUE(fails_with(decode_tpdo1(frame(0x185, {0x37, 0x06, 0x45, 0x23, 0x01}), kNode),
                           ErrorCode::kWrongLength, "Tpdo1.len"));
    EXPECT_TRUE(fails_with(decode_tpdo1(frame(0x185, {0x37, 0x06, 0x45, 0x23, 0x01, 0x00, 0x00}), kNode),
                           ErrorCode::kWrongLength, "Tpdo1.len"));
    EXPECT_TRUE(
        fails_with(decode_tpdo2(frame(0x285, {1, 2, 3, 4}), kNode), ErrorCode::kWrongLength, "Tpdo2.len"));
    EXPECT_TRUE(fails_with(decode_tpdo2(frame(0x285, {1, 2, 3, 4, 5, 6}), kNode), ErrorCode::kWrongLength,
                           "Tpdo2.len"));
    EXPECT_TRUE(
        fails_with(decode_rpdo1(frame(0x205, {1, 2, 3, 4, 5}), kNode), ErrorCode::kWrongLength, "Rpdo1.len"));
    EXPECT_TRUE(fails_with(decode_rpdo2(frame(0x305, {1, 2, 3, 4, 5, 6, 7}), kNode), ErrorCode::kWrongLength,
                           "Rpdo2.len"));
    EXPECT_TRUE(fails_with(decode_tpdo1(frame(0x186, {1, 2, 3, 4, 5, 6}), kNode), ErrorCode::kFieldOutOfRange,
                           "Tpdo1.cob_id"));
    EXPECT_TRUE(fails_with(decode_tpdo1(frame(0x285, {1, 2, 3, 4, 5, 6}), kNode), ErrorCode::kFieldOutOfRange,
                           "Tpdo1.cob_id"));
    EXPECT_TRUE(fails_with(decode_rpdo2(frame(0x205, {1, 2, 3, 4, 5, 6}), kNode), ErrorCode::kFieldOutOfRange,
                           "Rpdo2.cob_id"));
    EXPECT_TRUE(fails_with(decode_tpdo1(frame(0x185 | kCanRtrFlag, {}), kNode), ErrorCode::kFieldOutOfRange,
                           "CanFrame.can_id.rtr"));
    EXPECT_TRUE(fails_with(decode_tpdo1(frame(0x180, {1, 2, 3, 4, 5, 6}), 0), ErrorCode::kFieldOutOfRange,
                           "Pdo.node"));
    EXPECT_TRUE(fails_with(encode_tpdo1(0, {}), ErrorCode::kFieldOutOfRange, "Pdo.node"));
    EXPECT_TRUE(fails_with(encode_rpdo2(128, {}), ErrorCode::kFieldOutOfRange, "Pdo.node"));
    EXPECT_EQ(encode_tpdo2(127, {})->can_id, 0x2FFU);
    EXPECT_EQ(encode_rpdo1(1, {})->can_id, 0x201U);
}

TEST(canopen_Pdo, RandomRoundTrips) {
    std::mt19937 rng(402);
    for (int i = 0; i < 2000; ++i) {
        const auto node = static_cast<std::uint8_t>(1 + rng() % 127);
        const Tpdo1StatusPosition t1{static_cast<std::uint16_t>(rng()), static_cast<std::int32_t>(rng())};
        const Tpdo2VelocityMode t2{static_cast<std::int32_t>(rng()), static_cast<std::int8_t>(rng())};
        const Rpdo1ControlVelocity r1{static_cast<std::uint16_t>(rng()), static_cast<std::int32_t>(rng())};
        const Rpdo2ControlPosition r2{static_cast<std::uint16_t>(rng()), static_cast<std::int32_t>(rng())};
        EXPECT_EQ(*decode_tpdo1(*encode_tpdo1(node, t1), node), t1);
        EXPECT_EQ(*decode_tpdo2(*encode_tpdo2(node, t2), node), t2);
        EXPECT_EQ(*decode_rpdo1(*encode_rpdo1(node, r1), node), r1);
        EXPECT_EQ(*decode_rpdo2(*encode_rpdo2(node, r2), node), r2);
    }
}

// ------------------------------------------------------ mapping and comm ---

TEST(canopen_Pdo, MappingEntryBits) {
    EXPECT_EQ(encode_mapping_entry({0x6041, 0x00, 16}), 0x60410010U);
    EXPECT_EQ(encode_mapping_entry({0x6099, 0x02, 32}), 0x60990220U);
    EXPECT_EQ(*decode_mapping_entry(0x60640020U), (PdoMappingEntry{0x6064, 0, 32}));
    EXPECT_EQ(*decode_mapping_entry(0x20000101U), (PdoMappingEntry{0x2000, 1, 1}));
    EXPECT_EQ(*decode_mapping_entry(0x20000140U), (PdoMappingEntry{0x2000, 1, 64}));
    EXPECT_TRUE(
        fails_with(decode_mapping_entry(0x60410000U), ErrorCode::kFieldOutOfRange, "PdoMappingEntry.bits"));
    EXPECT_TRUE(
        fails_with(decode_mapping_entry(0x60410041U), ErrorCode::kFieldOutOfRange, "PdoMappingEntry.bits"));
}

TEST(canopen_Pdo, CheckMappingLengths) {
    for (const PdoConfig& pdo : default_pdo::kAll)
        EXPECT_EQ(check_mapping(pdo.mapping()), SdoAbortCode::kNone);
    const PdoMappingEntry two_words[] = {{0x6064, 0, 32}, {0x606C, 0, 32}};
    EXPECT_EQ(check_mapping(two_words), SdoAbortCode::kNone) << "exactly 64 bits";
    const PdoMappingEntry too_long[] = {{0x6064, 0, 32}, {0x606C, 0, 32}, {0x6041, 0, 8}};
    EXPECT_EQ(check_mapping(too_long), SdoAbortCode::kMappingTooLong);
    const PdoMappingEntry zero[] = {{0x6041, 0, 0}};
    EXPECT_EQ(check_mapping(zero), SdoAbortCode::kValueInvalid);
    EXPECT_EQ(check_mapping({}), SdoAbortCode::kNone);
}

TEST(canopen_Pdo, CobIdWord) {
    EXPECT_EQ(*encode_pdo_cob_id({0x185, true, false}), 0x40000185U);
    EXPECT_EQ(*encode_pdo_cob_id({0x185, false, false}), 0xC0000185U);
    EXPECT_EQ(*encode_pdo_cob_id({0x205, true, true}), 0x00000205U);
    EXPECT_EQ(*encode_pdo_cob_id({0x7FF, false, true}), 0x800007FFU);
    EXPECT_TRUE(
        fails_with(encode_pdo_cob_id({0x800, true, true}), ErrorCode::kFieldOutOfRange, "PdoCobId.can_id"));
    EXPECT_EQ(*decode_pdo_cob_id(0xC0000185U), (PdoCobId{0x185, false, false}));
    EXPECT_EQ(*decode_pdo_cob_id(0x00000205U), (PdoCobId{0x205, true, true}));
    EXPECT_TRUE(fails_with(decode_pdo_cob_id(0x20000185U), ErrorCode::kFieldOutOfRange, "PdoCobId.extended"));
    EXPECT_TRUE(fails_with(decode_pdo_cob_id(0x00000800U), ErrorCode::kFieldOutOfRange, "PdoCobId.can_id"));
    EXPECT_TRUE(fails_with(decode_pdo_cob_id(0x10000185U), ErrorCode::kFieldOutOfRange, "PdoCobId.can_id"));
}

TEST(canopen_Pdo, TransmissionTypeBounds) {
    for (unsigned t : {0U, 1U, 240U, 252U, 253U, 254U, 255U}) {
        EXPECT_TRUE(check_transmission_type(static_cast<std::uint8_t>(t)).ok()) << t;
    }
    for (unsigned t : {241U, 245U, 251U}) {
        EXPECT_TRUE(fails_with(check_transmission_type(static_cast<std::uint8_t>(t)),
                               ErrorCode::kFieldOutOfRange, "PdoCommParams.transmission_type"))
            << t;
    }
}

TEST(canopen_Pdo, DefaultMappingShape) {
    EXPECT_EQ(default_pdo::kTpdo1.communication_index(), 0x1800);
    EXPECT_EQ(default_pdo::kTpdo1.mapping_index(), 0x1A00);
    EXPECT_EQ(default_pdo::kTpdo2.mapping_index(), 0x1A01);
    EXPECT_EQ(default_pdo::kRpdo1.communication_index(), 0x1400);
    EXPECT_EQ(default_pdo::kRpdo2.mapping_index(), 0x1601);
    EXPECT_EQ(default_pdo::kTpdo1.payload_length(), 6U);
    EXPECT_EQ(default_pdo::kTpdo2.payload_length(), 5U);
    EXPECT_EQ(default_pdo::kRpdo1.payload_length(), 6U);
    EXPECT_EQ(default_pdo::kRpdo2.payload_length(), 6U);
    EXPECT_EQ(default_pdo::kTpdo2.function(), CobFunction::kTpdo2);
    EXPECT_EQ(default_pdo::kRpdo2.function(), CobFunction::kRpdo2);
    for (const PdoConfig& pdo : default_pdo::kAll) EXPECT_EQ(pdo.transmission_type, 1);
}

// ------------------------------------------------------------ drive setup ---

DriveSetupParams params() {
    DriveSetupParams p;
    p.drive_node = 5;
    p.master_node = 127;
    p.drive_heartbeat_ms = 100;
    p.master_heartbeat_ms = 100;
    p.master_timeout_ms = 300;
    return p;
}

TEST(canopen_DriveSetup, GoldenWriteList) {
    const SdoWrite expected[kDriveSetupWriteCount] = {
        // TPDO1: statusword + position actual
        {0x1800, 1, 4, 0xC0000185, false},
        {0x1800, 2, 1, 1, false},
        {0x1A00, 0, 1, 0, false},
        {0x1A00, 1, 4, 0x60410010, false},
        {0x1A00, 2, 4, 0x60640020, false},
        {0x1A00, 0, 1, 2, false},
        {0x1800, 1, 4, 0x40000185, false},
        // TPDO2: velocity actual + modes display
        {0x1801, 1, 4, 0xC0000285, false},
        {0x1801, 2, 1, 1, false},
        {0x1A01, 0, 1, 0, false},
        {0x1A01, 1, 4, 0x606C0020, false},
        {0x1A01, 2, 4, 0x60610008, false},
        {0x1A01, 0, 1, 2, false},
        {0x1801, 1, 4, 0x40000285, false},
        // RPDO1: controlword + target velocity
        {0x1400, 1, 4, 0x80000205, false},
        {0x1400, 2, 1, 1, false},
        {0x1600, 0, 1, 0, false},
        {0x1600, 1, 4, 0x60400010, false},
        {0x1600, 2, 4, 0x60FF0020, false},
        {0x1600, 0, 1, 2, false},
        {0x1400, 1, 4, 0x00000205, false},
        // RPDO2: controlword + target position
        {0x1401, 1, 4, 0x80000305, false},
        {0x1401, 2, 1, 1, false},
        {0x1601, 0, 1, 0, false},
        {0x1601, 1, 4, 0x60400010, false},
        {0x1601, 2, 4, 0x607A0020, false},
        {0x1601, 0, 1, 2, false},
        {0x1401, 1, 4, 0x00000305, false},
        // PDOs 3 and 4 off
        {0x1802, 1, 4, 0xC0000385, true},
        {0x1402, 1, 4, 0x80000405, true},
        {0x1803, 1, 4, 0xC0000485, true},
        {0x1403, 1, 4, 0x80000505, true},
        // heartbeat: drive produces every 100 ms, watches node 127 with 300 ms
        {0x1017, 0, 2, 100, false},
        {0x1016, 1, 4, 0x007F012C, false},
    };
    auto writes = drive_setup_writes(params());
    ASSERT_TRUE(writes.ok()) << writes.error().message();
    for (std::size_t i = 0; i < kDriveSetupWriteCount; ++i) {
        EXPECT_EQ((*writes)[i], expected[i])
            << "write " << i << " 0x" << std::hex << (*writes)[i].index << ":" << int{(*writes)[i].sub};
    }
    EXPECT_EQ((*writes)[0].bytes(), (std::array<std::uint8_t, 4>{0x85, 0x01, 0x00, 0xC0}));
}

TEST(canopen_DriveSetup, ParameterBounds) {
    auto p = params();
    p.drive_node = 0;
    EXPECT_TRUE(
        fails_with(drive_setup_writes(p), ErrorCode::kFieldOutOfRange, "DriveSetupParams.drive_node"));
    p = params();
    p.drive_node = 128;
    EXPECT_TRUE(
        fails_with(drive_setup_writes(p), ErrorCode::kFieldOutOfRange, "DriveSetupParams.drive_node"));
    p = params();
    p.master_node = 0;
    EXPECT_TRUE(
        fails_with(drive_setup_writes(p), ErrorCode::kFieldOutOfRange, "DriveSetupParams.master_node"));
    p = params();
    p.master_node = 5;
    EXPECT_TRUE(fails_with(drive_setup_writes(p), ErrorCode::kInconsistent, "DriveSetupParams.master_node"));
    p = params();
    p.master_timeout_ms = 100;  // must exceed the producer period
    EXPECT_TRUE(
        fails_with(drive_setup_writes(p), ErrorCode::kInconsistent, "DriveSetupParams.master_timeout_ms"));
    p.master_timeout_ms = 101;
    EXPECT_TRUE(drive_setup_writes(p).ok());
    p = params();
    p.master_heartbeat_ms = 0;
    EXPECT_TRUE(
        fails_with(drive_setup_writes(p), ErrorCode::kInconsistent, "DriveSetupParams.master_timeout_ms"));
    p.master_timeout_ms = 0;  // monitoring off
    auto off = drive_setup_writes(p);
    ASSERT_TRUE(off.ok());
    EXPECT_EQ(off->back(), (SdoWrite{0x1016, 1, 4, 0, false}));
    p = params();
    p.drive_node = 127;
    p.master_node = 1;
    auto high = drive_setup_writes(p);
    ASSERT_TRUE(high.ok());
    EXPECT_EQ((*high)[0].value, 0xC00001FFU);
}

// A drive dictionary that enforces the remap rules CANopenNode enforces.
class RemapRulesDictionary : public ObjectDictionary {
public:
    RemapRulesDictionary() {
        for (std::uint16_t n = 0; n < 4; ++n) {
            comm_[0x1800 + n] = {0xC0000180U + 0x100U * n + 5, 255};  // vendor default: invalid
            comm_[0x1400 + n] = {0x80000200U + 0x100U * n + 5, 255};
            mapping_[0x1A00 + n] = {};
            mapping_[0x1600 + n] = {};
        }
    }
    std::map<std::uint16_t, std::pair<std::uint32_t, std::uint8_t>> comm_;  // cob word, type
    std::map<std::uint16_t, std::vector<std::uint32_t>> mapping_;           // entries (size = sub0)
    std::map<std::uint16_t, std::vector<std::uint32_t>> staged_;            // entries written while sub0 = 0
    std::uint16_t producer_ms = 0;
    std::uint32_t consumer = 0;

    SdoAbortCode read(std::uint16_t, std::uint8_t, MutableByteSpan, std::size_t&) override {
        return SdoAbortCode::kUnsupportedAccess;
    }

    SdoAbortCode write(std::uint16_t index, std::uint8_t sub, ByteSpan value) override {
        std::uint32_t v = 0;
        for (std::size_t i = 0; i < value.size() && i < 4; ++i)
            v |= static_cast<std::uint32_t>(value[i]) << (8 * i);
        if (index == od::kProducerHeartbeatTime && sub == 0) {
            if (value.size() != 2) return SdoAbortCode::kLengthMismatch;
            producer_ms = static_cast<std::uint16_t>(v);
            return SdoAbortCode::kNone;
        }
        if (index == od::kConsumerHeartbeatTime && sub == 1) {
            if (value.size() != 4) return SdoAbortCode::kLengthMismatch;
            consumer = v;
            return SdoAbortCode::kNone;
        }
        if (auto it = comm_.find(index); it != comm_.end())
            return write_comm(index, it->second, sub, value.size(), v);
        if (mapping_.count(index)) return write_mapping(index, sub, value.size(), v);
        return SdoAbortCode::kObjectDoesNotExist;
    }

private:
    std::uint16_t comm_of(std::uint16_t mapping_index) const {
        return static_cast<std::uint16_t>(mapping_index - 0x200);  // 0x1A0n -> 0x180n, 0x160n -> 0x140n
    }

    SdoAbortCode write_comm(std::uint16_t index, std::pair<std::uint32_t, std::uint8_t>& comm,
                            std::uint8_t sub, std::size_t size, std::uint32_t v) {
        const bool valid = (comm.first & kPdoCobIdInvalid) == 0;
        if (sub == 1) {
            if (size != 4) return SdoAbortCode::kLengthMismatch;
            const bool becomes_valid = (v & kPdoCobIdInvalid) == 0;
            if (valid && becomes_valid && (v & 0x7FF) != (comm.first & 0x7FF))
                return SdoAbortCode::kValueInvalid;
            const std::uint16_t map = static_cast<std::uint16_t>(index + 0x200);
            if (becomes_valid && mapping_[map].empty()) return SdoAbortCode::kValueInvalid;
            comm.first = v;
            return SdoAbortCode::kNone;
        }
        if (sub == 2) {
            if (size != 1) return SdoAbortCode::kLengthMismatch;
            comm.second = static_cast<std::uint8_t>(v);
            return SdoAbortCode::kNone;
        }
        return SdoAbortCode::kNoSubIndex;
    }

    SdoAbortCode write_mapping(std::uint16_t index, std::uint8_t sub, std::size_t size, std::uint32_t v) {
        if ((comm_[comm_of(index)].first & kPdoCobIdInvalid) == 0) return SdoAbortCode::kDeviceState;
        auto& staged = staged_[index];
        if (sub == 0) {
            if (size != 1) return SdoAbortCode::kLengthMismatch;
            if (v == 0) {
                mapping_[index].clear();
                staged.assign(8, 0);
                return SdoAbortCode::kNone;
            }
            if (!mapping_[index].empty()) return SdoAbortCode::kDeviceState;
            std::vector<PdoMappingEntry> entries;
            for (std::uint32_t i = 0; i < v && i < staged.size(); ++i) {
                auto e = decode_mapping_entry(staged[i]);
                if (!e) return SdoAbortCode::kValueInvalid;
                entries.push_back(*e);
            }
            if (entries.size() != v) return SdoAbortCode::kValueInvalid;
            if (auto code = check_mapping(entries); code != SdoAbortCode::kNone) return code;
            mapping_[index].assign(staged.begin(), staged.begin() + v);
            return SdoAbortCode::kNone;
        }
        if (size != 4) return SdoAbortCode::kLengthMismatch;
        if (!mapping_[index].empty()) return SdoAbortCode::kDeviceState;  // sub0 != 0
        if (sub > 8 || staged.empty()) return SdoAbortCode::kNoSubIndex;
        staged[sub - 1] = v;
        return SdoAbortCode::kNone;
    }
};

TEST(canopen_DriveSetup, WriteListInstallsTheMappingOnADriveThatEnforcesRemapRules) {
    RemapRulesDictionary drive;
    std::array<std::uint8_t, 16> server_buffer{};
    SdoServer server(5, drive, server_buffer);
    SdoClient client(5);
    auto writes = drive_setup_writes(params());
    ASSERT_TRUE(writes.ok());
    for (const SdoWrite& w : *writes) {
        const auto bytes = w.bytes();
        auto request = client.start_download(w.index, w.sub, ByteSpan(bytes.data(), w.size));
        ASSERT_TRUE(request.ok());
        auto reply = server.on_frame(*request);
        ASSERT_TRUE(reply.has_value());
        const SdoStep step = client.on_frame(*reply);
        ASSERT_EQ(step.status, SdoStatus::kDone)
            << std::hex << w.index << ":" << int{w.sub} << " aborted " << to_u32(step.abort_code);
    }
    EXPECT_EQ(drive.comm_[0x1800].first, 0x40000185U);
    EXPECT_EQ(drive.comm_[0x1800].second, 1);
    EXPECT_EQ(drive.mapping_[0x1A00], (std::vector<std::uint32_t>{0x60410010, 0x60640020}));
    EXPECT_EQ(drive.mapping_[0x1A01], (std::vector<std::uint32_t>{0x606C0020, 0x60610008}));
    EXPECT_EQ(drive.mapping_[0x1600], (std::vector<std::uint32_t>{0x60400010, 0x60FF0020}));
    EXPECT_EQ(drive.mapping_[0x1601], (std::vector<std::uint32_t>{0x60400010, 0x607A0020}));
    EXPECT_EQ(drive.comm_[0x1401].first, 0x00000305U);
    EXPECT_NE(drive.comm_[0x1802].first & kPdoCobIdInvalid, 0U);
    EXPECT_NE(drive.comm_[0x1403].first & kPdoCobIdInvalid, 0U);
    EXPECT_EQ(drive.producer_ms, 100);
    EXPECT_EQ(drive.consumer, 0x007F012CU);
}

TEST(canopen_DriveSetup, TheRulesDictionaryRefusesAWrongOrder) {
    // Proves the dictionary above can fail: mapping while the PDO is valid.
    RemapRulesDictionary drive;
    drive.comm_[0x1800].first = 0x40000185U;
    const std::uint8_t zero[1] = {0};
    EXPECT_EQ(drive.write(0x1A00, 0, zero), SdoAbortCode::kDeviceState);
    drive.comm_[0x1800].first = 0xC0000185U;
    ASSERT_EQ(drive.write(0x1A00, 0, zero), SdoAbortCode::kNone);
    const std::uint8_t enable[4] = {0x85, 0x01, 0x00, 0x40};
    EXPECT_EQ(drive.write(0x1800, 1, enable), SdoAbortCode::kValueInvalid) << "enabling with 0 entries";
    const std::uint8_t three[1] = {3};
    const std::uint8_t e32[4] = {0x20, 0x00, 0x64, 0x60};
    ASSERT_EQ(drive.write(0x1A00, 1, e32), SdoAbortCode::kNone);
    ASSERT_EQ(drive.write(0x1A00, 2, e32), SdoAbortCode::kNone);
    ASSERT_EQ(drive.write(0x1A00, 3, e32), SdoAbortCode::kNone);
    EXPECT_EQ(drive.write(0x1A00, 0, three), SdoAbortCode::kMappingTooLong) << "96 bits";
}

}  // namespace
}  // namespace emask::protocol::canopen
