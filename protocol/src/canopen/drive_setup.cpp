#include "emask/protocol/canopen/drive_setup.hpp"

#include "emask/protocol/canopen/cob_id.hpp"
#include "emask/protocol/canopen/nmt.hpp"
#include "emask/protocol/canopen/objects.hpp"
#include "emask/protocol/canopen/pdo.hpp"

namespace emask::protocol::canopen {
namespace {

class WriteList {
public:
    void add(std::uint16_t index, std::uint8_t sub, std::uint8_t size, std::uint32_t value,
             bool optional = false) noexcept {
        if (count_ < list_.size()) list_[count_] = SdoWrite{index, sub, size, value, optional};
        ++count_;
    }
    std::size_t count() const noexcept { return count_; }
    const DriveSetupWrites& list() const noexcept { return list_; }

private:
    DriveSetupWrites list_{};
    std::size_t count_ = 0;
};

// COB-ID word for sub-index 1: TPDOs never answer RTR (bit 30).
std::uint32_t cob_word(const PdoConfig& pdo, std::uint8_t node, bool valid) noexcept {
    std::uint32_t raw = static_cast<std::uint32_t>(base_id(pdo.function()) + node);
    if (!valid) raw |= kPdoCobIdInvalid;
    if (pdo.direction == PdoDirection::kTransmit) raw |= kPdoCobIdNoRtr;
    return raw;
}

void add_pdo(WriteList& out, const PdoConfig& pdo, std::uint8_t node) noexcept {
    const std::uint16_t comm = pdo.communication_index();
    const std::uint16_t map = pdo.mapping_index();
    out.add(comm, od::pdo_comm_sub::kCobId, 4, cob_word(pdo, node, false));
    out.add(comm, od::pdo_comm_sub::kTransmissionType, 1, pdo.transmission_type);
    out.add(map, 0, 1, 0);
    std::uint8_t sub = 1;
    for (const auto& entry : pdo.mapping()) out.add(map, sub++, 4, encode_mapping_entry(entry));
    out.add(map, 0, 1, pdo.entry_count);
    out.add(comm, od::pdo_comm_sub::kCobId, 4, cob_word(pdo, node, true));
}

}  // namespace

Result<DriveSetupWrites> drive_setup_writes(const DriveSetupParams& params) noexcept {
    if (!is_valid_node_id(params.drive_node)) {
        return fail(ErrorCode::kFieldOutOfRange, "DriveSetupParams.drive_node", 0);
    }
    if (!is_valid_node_id(params.master_node)) {
        return fail(ErrorCode::kFieldOutOfRange, "DriveSetupParams.master_node", 0);
    }
    if (params.master_node == params.drive_node) {
        return fail(ErrorCode::kInconsistent, "DriveSetupParams.master_node", 0);
    }
    if (params.master_timeout_ms != 0 &&
        (params.master_heartbeat_ms == 0 || params.master_timeout_ms <= params.master_heartbeat_ms)) {
        return fail(ErrorCode::kInconsistent, "DriveSetupParams.master_timeout_ms", 0);
    }

    WriteList out;
    for (const auto& pdo : default_pdo::kAll) add_pdo(out, pdo, params.drive_node);
    // PDOs 3 and 4 stay off so vendor defaults do not load the bus.
    for (std::uint8_t n = 3; n <= 4; ++n) {
        for (auto dir : {PdoDirection::kTransmit, PdoDirection::kReceive}) {
            PdoConfig unused;
            unused.direction = dir;
            unused.number = n;
            out.add(unused.communication_index(), od::pdo_comm_sub::kCobId, 4,
                    cob_word(unused, params.drive_node, false), true);
        }
    }
    out.add(od::kProducerHeartbeatTime, 0, 2, params.drive_heartbeat_ms);
    auto consumer = encode_heartbeat_consumer(HeartbeatConsumer{
        params.master_timeout_ms == 0 ? std::uint8_t{0} : params.master_node, params.master_timeout_ms});
    if (!consumer) return consumer.error();
    out.add(od::kConsumerHeartbeatTime, 1, 4, *consumer);

    if (out.count() != kDriveSetupWriteCount) return fail(ErrorCode::kInconsistent, "DriveSetupWrites", 0);
    return out.list();
}

}  // namespace emask::protocol::canopen
