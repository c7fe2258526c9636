#include "drive_test_support.hpp"

#include "emask/protocol/canopen/drive_setup.hpp"
#include "emask/protocol/canopen/nmt.hpp"
#include "emask/protocol/canopen/pdo.hpp"
#include "emask/protocol/canopen/sync.hpp"

namespace emask::sim::testing {

double counts_per_deg() { return static_cast<double>(1U << 20) / 360.0; }

VirtualDriveOptions DriveHarness::quiet_options() {
    VirtualDriveOptions o;
    o.ripple_pct = 0;
    o.stutter_rate_per_s = 0;
    return o;
}

DriveHarness::DriveHarness(VirtualDriveOptions options, std::uint64_t seed) : world(seed) {
    auto created = VirtualDrive::create(world, options);
    EXPECT_TRUE(created.has_value()) << (created ? "" : created.status().message());
    if (!created) return;
    drive = std::move(created).value();
    drive->attach([this](const co::CanFrame& f) { sent.push_back({f, now_us}); });
    drive->tick(now_us);
}

void DriveHarness::run_us(drivers::MonotonicUs us, drivers::MonotonicUs step_us) {
    const drivers::MonotonicUs end = now_us + us;
    while (now_us < end) {
        now_us = std::min(end, now_us + step_us);
        drive->tick(now_us);
    }
}

void DriveHarness::deliver(const co::CanFrame& frame) {
    drive->on_frame(frame, now_us);
    drive->tick(now_us);
}

void DriveHarness::nmt(co::NmtCommand command, std::uint8_t node) {
    deliver(*co::encode_nmt({command, node}));
}

void DriveHarness::sync() { deliver(*co::encode_sync({})); }

std::optional<co::CanFrame> DriveHarness::sdo_raw(const co::CanFrame& request) {
    const std::size_t before = sent.size();
    deliver(request);
    for (std::size_t i = before; i < sent.size(); ++i)
        if (sent[i].frame.can_id == 0x581) return sent[i].frame;
    return std::nullopt;
}

co::SdoAbortCode DriveHarness::sdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                         std::uint8_t size) {
    co::SdoInitiate req;
    req.index = index;
    req.sub = sub;
    req.expedited = true;
    req.size_indicated = true;
    req.size = size;
    for (std::size_t i = 0; i < size; ++i) req.data[i] = static_cast<std::uint8_t>(value >> (8 * i));
    const auto reply = sdo_raw(*co::encode_sdo_request(1, req));
    if (!reply) return co::SdoAbortCode::kTimeout;
    const auto r = co::decode_sdo_response(*reply, 1);
    if (!r) return co::SdoAbortCode::kGeneral;
    if (const auto* a = std::get_if<co::SdoAbort>(&*r)) return a->code;
    EXPECT_TRUE(std::holds_alternative<co::SdoInitiateDownloadResponse>(*r));
    return co::SdoAbortCode::kNone;
}

std::uint32_t DriveHarness::sdo_read(std::uint16_t index, std::uint8_t sub, co::SdoAbortCode* abort) {
    if (abort) *abort = co::SdoAbortCode::kNone;
    const auto reply = sdo_raw(*co::encode_sdo_request(1, co::SdoInitiateUploadRequest{index, sub}));
    if (!reply) {
        if (abort) *abort = co::SdoAbortCode::kTimeout;
        return 0;
    }
    const auto r = co::decode_sdo_response(*reply, 1);
    if (!r) {
        if (abort) *abort = co::SdoAbortCode::kGeneral;
        return 0;
    }
    if (const auto* a = std::get_if<co::SdoAbort>(&*r)) {
        if (abort) *abort = a->code;
        return 0;
    }
    const auto* init = std::get_if<co::SdoInitiate>(&*r);
    if (!init || !init->expedited) {
        if (abort) *abort = co::SdoAbortCode::kGeneral;
        return 0;
    }
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < init->size && i < 4; ++i)
        v |= static_cast<std::uint32_t>(init->data[i]) << (8 * i);
    return v;
}

void DriveHarness::bring_up_with_emask_mapping() {
    run_us(100'000);  // boot-up
    co::DriveSetupParams params;
    params.drive_node = 1;
    params.master_node = 127;
    params.master_timeout_ms = 0;  // these tests send no master heartbeat
    const auto writes = co::drive_setup_writes(params);
    ASSERT_TRUE(writes.ok());
    for (const auto& w : *writes)
        ASSERT_EQ(sdo_write(w.index, w.sub, w.value, w.size), co::SdoAbortCode::kNone)
            << std::hex << w.index << ":" << int(w.sub);
    nmt(co::NmtCommand::kStart);
}

void DriveHarness::rpdo1(std::uint16_t controlword, std::int32_t target_velocity) {
    deliver(*co::encode_rpdo1(1, {controlword, target_velocity}));
}
void DriveHarness::rpdo2(std::uint16_t controlword, std::int32_t target_position) {
    deliver(*co::encode_rpdo2(1, {controlword, target_position}));
}

void DriveHarness::cycle(drivers::MonotonicUs us, std::uint16_t controlword, std::int32_t value,
                         bool rpdo2_frame) {
    const drivers::MonotonicUs end = now_us + us;
    while (now_us < end) {
        sync();
        run_us(1'000);
        if (rpdo2_frame)
            rpdo2(controlword, value);
        else
            rpdo1(controlword, value);
        run_us(9'000);
    }
}

void DriveHarness::enable(bool rpdo2_frame) {
    for (std::uint16_t cw : {0x06, 0x07, 0x0F}) cycle(20'000, cw, 0, rpdo2_frame);
}

std::vector<Sent> DriveHarness::frames_with_id(std::uint32_t id) const {
    std::vector<Sent> out;
    for (const auto& s : sent)
        if (s.frame.can_id == id) out.push_back(s);
    return out;
}

}  // namespace emask::sim::testing
