#include "emask/protocol/canopen/sdo_client.hpp"

#include <algorithm>
#include <limits>

#include "emask/protocol/canopen/cob_id.hpp"

namespace emask::protocol::canopen {

Result<CanFrame> SdoClient::check_start(MutableByteSpan buffer, std::size_t value_size) const noexcept {
    if (!is_valid_node_id(node_)) return fail(ErrorCode::kFieldOutOfRange, "SdoClient.node", kCanIdOffset);
    if (busy()) return fail(ErrorCode::kInconsistent, "SdoClient.busy", 0);
    if (buffer.empty() && value_size == 0) return fail(ErrorCode::kWrongLength, "SdoClient.buffer", 0);
    return CanFrame{};
}

Result<CanFrame> SdoClient::start_upload(std::uint16_t index, std::uint8_t sub,
                                         MutableByteSpan buffer) noexcept {
    if (auto ok = check_start(buffer, 0); !ok) return ok;
    auto frame = encode_sdo_request(node_, SdoInitiateUploadRequest{index, sub});
    if (!frame) return frame;
    phase_ = Phase::kUploadInitiate;
    index_ = index;
    sub_ = sub;
    toggle_ = false;
    size_indicated_ = false;
    expected_size_ = 0;
    transferred_ = 0;
    buffer_ = buffer;
    value_ = {};
    return frame;
}

Result<CanFrame> SdoClient::start_download(std::uint16_t index, std::uint8_t sub, ByteSpan value) noexcept {
    if (value.empty()) return fail(ErrorCode::kWrongLength, "SdoClient.value", 0);
    if (static_cast<std::uint64_t>(value.size()) > std::numeric_limits<std::uint32_t>::max()) {
        return fail(ErrorCode::kWrongLength, "SdoClient.value", 0);
    }
    if (auto ok = check_start({}, value.size()); !ok) return ok;
    SdoInitiate initiate;
    initiate.index = index;
    initiate.sub = sub;
    initiate.size_indicated = true;
    initiate.size = static_cast<std::uint32_t>(value.size());
    initiate.expedited = value.size() <= kSdoExpeditedMax;
    if (initiate.expedited) std::copy(value.begin(), value.end(), initiate.data.begin());
    auto frame = encode_sdo_request(node_, initiate);
    if (!frame) return frame;
    phase_ = Phase::kDownloadInitiate;
    index_ = index;
    sub_ = sub;
    toggle_ = false;
    last_sent_ = initiate.expedited;
    transferred_ = 0;
    in_flight_ = 0;
    value_ = value;
    buffer_ = {};
    return frame;
}

SdoStep SdoClient::client_abort(SdoAbortCode code, std::optional<DecodeError> error) noexcept {
    SdoStep step;
    step.status = SdoStatus::kAborted;
    step.abort_code = code;
    step.error = error;
    auto frame = encode_sdo_request(node_, SdoAbort{index_, sub_, code});
    if (frame) step.frame = *frame;
    phase_ = Phase::kIdle;
    return step;
}

SdoStep SdoClient::send(const SdoRequest& request) noexcept {
    auto frame = encode_sdo_request(node_, request);
    if (!frame) return client_abort(SdoAbortCode::kGeneral, frame.error());
    SdoStep step;
    step.status = SdoStatus::kSend;
    step.frame = *frame;
    return step;
}

SdoStep SdoClient::done(std::size_t size, bool size_exact) noexcept {
    phase_ = Phase::kIdle;
    SdoStep step;
    step.status = SdoStatus::kDone;
    step.size = size;
    step.size_exact = size_exact;
    return step;
}

SdoStep SdoClient::abort(SdoAbortCode code) noexcept {
    if (!busy()) return {};
    return client_abort(code == SdoAbortCode::kNone ? SdoAbortCode::kGeneral : code);
}

SdoStep SdoClient::on_timeout() noexcept {
    if (!busy()) return {};
    return client_abort(SdoAbortCode::kTimeout);
}

SdoStep SdoClient::on_frame(const CanFrame& frame) noexcept {
    if (!busy() || !is_valid_node_id(node_)) return {};
    if (frame.can_id != static_cast<std::uint32_t>(base_id(CobFunction::kSdoResponse) + node_)) return {};
    auto response = decode_sdo_response(frame, node_);
    if (!response) return client_abort(SdoAbortCode::kInvalidCommand, response.error());
    if (const auto* a = std::get_if<SdoAbort>(&*response)) {
        phase_ = Phase::kIdle;
        SdoStep step;
        step.status = SdoStatus::kAborted;
        step.abort_code = a->code;
        return step;
    }
    switch (phase_) {
        case Phase::kDownloadInitiate: return on_download_initiate(*response);
        case Phase::kDownloadSegment: return on_download_segment(*response);
        case Phase::kUploadInitiate: return on_upload_initiate(*response);
        case Phase::kUploadSegment: return on_upload_segment(*response);
        case Phase::kIdle: break;
    }
    return {};
}

SdoStep SdoClient::next_download_segment() noexcept {
    SdoSegment segment;
    segment.toggle = toggle_;
    const std::size_t left = value_.size() - transferred_;
    in_flight_ = std::min(left, kSdoSegmentMax);
    segment.length = static_cast<std::uint8_t>(in_flight_);
    segment.last = in_flight_ == left;
    std::copy_n(value_.begin() + static_cast<std::ptrdiff_t>(transferred_), in_flight_, segment.data.begin());
    last_sent_ = segment.last;
    phase_ = Phase::kDownloadSegment;
    return send(segment);
}

SdoStep SdoClient::on_download_initiate(const SdoResponse& response) noexcept {
    const auto* ack = std::get_if<SdoInitiateDownloadResponse>(&response);
    if (!ack) return client_abort(SdoAbortCode::kInvalidCommand);
    if (ack->index != index_ || ack->sub != sub_) return client_abort(SdoAbortCode::kParameterIncompatible);
    if (last_sent_) return done(0, true);  // expedited
    return next_download_segment();
}

SdoStep SdoClient::on_download_segment(const SdoResponse& response) noexcept {
    const auto* ack = std::get_if<SdoDownloadSegmentResponse>(&response);
    if (!ack) return client_abort(SdoAbortCode::kInvalidCommand);
    if (ack->toggle != toggle_) return client_abort(SdoAbortCode::kToggleBit);
    transferred_ += in_flight_;
    in_flight_ = 0;
    if (last_sent_) return done(0, true);
    toggle_ = !toggle_;
    return next_download_segment();
}

SdoStep SdoClient::on_upload_initiate(const SdoResponse& response) noexcept {
    const auto* init = std::get_if<SdoInitiate>(&response);
    if (!init) return client_abort(SdoAbortCode::kInvalidCommand);
    if (init->index != index_ || init->sub != sub_) return client_abort(SdoAbortCode::kParameterIncompatible);
    if (init->expedited) {
        if (init->size_indicated) {
            if (init->size > buffer_.size()) return client_abort(SdoAbortCode::kLengthMismatch);
            std::copy_n(init->data.begin(), init->size, buffer_.begin());
            return done(init->size, true);
        }
        // No size (0x42): hand over what fits; the caller knows the type length.
        const std::size_t n = std::min(kSdoExpeditedMax, buffer_.size());
        std::copy_n(init->data.begin(), n, buffer_.begin());
        return done(n, false);
    }
    size_indicated_ = init->size_indicated;
    expected_size_ = init->size;
    if (size_indicated_ && expected_size_ > buffer_.size())
        return client_abort(SdoAbortCode::kLengthMismatch);
    transferred_ = 0;
    toggle_ = false;
    phase_ = Phase::kUploadSegment;
    return send(SdoUploadSegmentRequest{toggle_});
}

SdoStep SdoClient::on_upload_segment(const SdoResponse& response) noexcept {
    const auto* segment = std::get_if<SdoSegment>(&response);
    if (!segment) return client_abort(SdoAbortCode::kInvalidCommand);
    if (segment->toggle != toggle_) return client_abort(SdoAbortCode::kToggleBit);
    const std::size_t total = transferred_ + segment->length;
    const std::size_t limit = size_indicated_ ? expected_size_ : buffer_.size();
    if (total > limit || total > buffer_.size()) return client_abort(SdoAbortCode::kLengthMismatch);
    std::copy_n(segment->data.begin(), segment->length,
                buffer_.begin() + static_cast<std::ptrdiff_t>(transferred_));
    transferred_ = total;
    if (segment->last) {
        if (size_indicated_ && transferred_ != expected_size_)
            return client_abort(SdoAbortCode::kLengthMismatch);
        return done(transferred_, true);
    }
    toggle_ = !toggle_;
    return send(SdoUploadSegmentRequest{toggle_});
}

}  // namespace emask::protocol::canopen
