#include "emask/protocol/canopen/sdo_server.hpp"

#include <algorithm>
#include <type_traits>

#include "emask/protocol/canopen/cob_id.hpp"

namespace emask::protocol::canopen {

CanFrame SdoServer::reply(const SdoResponse& response) noexcept {
    // Cannot fail: the node id is checked in on_frame() and every response
    // built here has in-range sizes.
    auto frame = encode_sdo_response(node_, response);
    return frame ? *frame : CanFrame{};
}

CanFrame SdoServer::abort(std::uint16_t index, std::uint8_t sub, SdoAbortCode code) noexcept {
    phase_ = Phase::kIdle;
    return reply(SdoAbort{index, sub, code});
}

std::optional<CanFrame> SdoServer::on_timeout() noexcept {
    if (!busy() || !is_valid_node_id(node_)) return std::nullopt;
    return abort(index_, sub_, SdoAbortCode::kTimeout);
}

std::optional<CanFrame> SdoServer::on_frame(const CanFrame& frame) noexcept {
    if (!is_valid_node_id(node_)) return std::nullopt;
    if (frame.can_id != static_cast<std::uint32_t>(base_id(CobFunction::kSdoRequest) + node_))
        return std::nullopt;
    last_error_.reset();
    auto request = decode_sdo_request(frame, node_);
    if (!request) {
        last_error_ = request.error();
        std::uint16_t index = index_;
        std::uint8_t sub = sub_;
        if (!busy()) {
            // Echo the multiplexer the client probably meant, when there is one.
            index = frame.len >= 3 ? load_le<std::uint16_t>(frame.data.data() + 1) : 0;
            sub = frame.len >= 4 ? frame.data[3] : 0;
        }
        return abort(index, sub, SdoAbortCode::kInvalidCommand);
    }
    return std::visit(
        [this](const auto& m) -> std::optional<CanFrame> {
            using T = std::decay_t<decltype(m)>;
            if constexpr (std::is_same_v<T, SdoInitiate>) {
                return on_initiate_download(m);
            } else if constexpr (std::is_same_v<T, SdoSegment>) {
                return on_download_segment(m);
            } else if constexpr (std::is_same_v<T, SdoInitiateUploadRequest>) {
                return on_initiate_upload(m);
            } else if constexpr (std::is_same_v<T, SdoUploadSegmentRequest>) {
                return on_upload_segment(m);
            } else {
                phase_ = Phase::kIdle;  // client abort: no reply
                return std::nullopt;
            }
        },
        *request);
}

CanFrame SdoServer::on_initiate_download(const SdoInitiate& request) noexcept {
    phase_ = Phase::kIdle;
    index_ = request.index;
    sub_ = request.sub;
    if (request.expedited) {
        const SdoAbortCode code =
            dictionary_.write(index_, sub_, ByteSpan(request.data.data(), request.size));
        if (code != SdoAbortCode::kNone) return abort(index_, sub_, code);
        return reply(SdoInitiateDownloadResponse{index_, sub_});
    }
    if (request.size_indicated && request.size > buffer_.size()) {
        return abort(index_, sub_, SdoAbortCode::kLengthMismatch);
    }
    phase_ = Phase::kDownloading;
    toggle_ = false;
    size_indicated_ = request.size_indicated;
    size_ = request.size;
    position_ = 0;
    return reply(SdoInitiateDownloadResponse{index_, sub_});
}

CanFrame SdoServer::on_download_segment(const SdoSegment& request) noexcept {
    if (phase_ != Phase::kDownloading) {
        return busy() ? abort(index_, sub_, SdoAbortCode::kInvalidCommand)
                      : abort(0, 0, SdoAbortCode::kInvalidCommand);
    }
    if (request.toggle != toggle_) return abort(index_, sub_, SdoAbortCode::kToggleBit);
    const std::size_t total = position_ + request.length;
    const std::size_t limit = size_indicated_ ? size_ : buffer_.size();
    if (total > limit || total > buffer_.size()) return abort(index_, sub_, SdoAbortCode::kLengthMismatch);
    std::copy_n(request.data.begin(), request.length,
                buffer_.begin() + static_cast<std::ptrdiff_t>(position_));
    position_ = total;
    if (request.last) {
        if (size_indicated_ && position_ != size_) return abort(index_, sub_, SdoAbortCode::kLengthMismatch);
        const SdoAbortCode code = dictionary_.write(index_, sub_, ByteSpan(buffer_.data(), position_));
        if (code != SdoAbortCode::kNone) return abort(index_, sub_, code);
        phase_ = Phase::kIdle;
        return reply(SdoDownloadSegmentResponse{request.toggle});
    }
    toggle_ = !toggle_;
    return reply(SdoDownloadSegmentResponse{request.toggle});
}

CanFrame SdoServer::on_initiate_upload(const SdoInitiateUploadRequest& request) noexcept {
    phase_ = Phase::kIdle;
    index_ = request.index;
    sub_ = request.sub;
    std::size_t size = 0;
    const SdoAbortCode code = dictionary_.read(index_, sub_, buffer_, size);
    if (code != SdoAbortCode::kNone) return abort(index_, sub_, code);
    if (size > buffer_.size() || static_cast<std::uint64_t>(size) > 0xFFFFFFFFULL)
        return abort(index_, sub_, SdoAbortCode::kGeneral);
    SdoInitiate response;
    response.index = index_;
    response.sub = sub_;
    response.size_indicated = true;
    response.size = static_cast<std::uint32_t>(size);
    if (size >= 1 && size <= kSdoExpeditedMax) {
        response.expedited = true;
        std::copy_n(buffer_.begin(), size, response.data.begin());
        return reply(response);
    }
    phase_ = Phase::kUploading;
    toggle_ = false;
    size_ = size;
    position_ = 0;
    return reply(response);
}

CanFrame SdoServer::on_upload_segment(const SdoUploadSegmentRequest& request) noexcept {
    if (phase_ != Phase::kUploading) {
        return busy() ? abort(index_, sub_, SdoAbortCode::kInvalidCommand)
                      : abort(0, 0, SdoAbortCode::kInvalidCommand);
    }
    if (request.toggle != toggle_) return abort(index_, sub_, SdoAbortCode::kToggleBit);
    SdoSegment segment;
    segment.toggle = toggle_;
    const std::size_t chunk = std::min(kSdoSegmentMax, size_ - position_);
    segment.length = static_cast<std::uint8_t>(chunk);
    std::copy_n(buffer_.begin() + static_cast<std::ptrdiff_t>(position_), chunk, segment.data.begin());
    position_ += chunk;
    segment.last = position_ == size_;
    if (segment.last) {
        phase_ = Phase::kIdle;
    } else {
        toggle_ = !toggle_;
    }
    return reply(segment);
}

}  // namespace emask::protocol::canopen
