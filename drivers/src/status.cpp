#include "emask/drivers/status.hpp"

#include <cerrno>
#include <cstring>

namespace emask::drivers {

const char* to_string(StatusCode code) noexcept {
    switch (code) {
        case StatusCode::kOk: return "ok";
        case StatusCode::kInvalidArgument: return "invalid-argument";
        case StatusCode::kNotFound: return "not-found";
        case StatusCode::kPermission: return "permission-denied";
        case StatusCode::kBusy: return "busy";
        case StatusCode::kTimeout: return "timeout";
        case StatusCode::kDisconnected: return "disconnected";
        case StatusCode::kProtocol: return "protocol-error";
        case StatusCode::kBadState: return "bad-state";
        case StatusCode::kUnsupported: return "unsupported";
        case StatusCode::kIo: return "io-error";
    }
    return "unknown";
}

namespace {

StatusCode code_for_errno(int err) noexcept {
    switch (err) {
        case ENOENT:
        case ENODEV:
        case ENXIO: return StatusCode::kNotFound;
        case EACCES:
        case EPERM: return StatusCode::kPermission;
        case EBUSY: return StatusCode::kBusy;
        case ETIMEDOUT:
        case EAGAIN: return StatusCode::kTimeout;
        case ESHUTDOWN:
        case ENETDOWN:
        case ECONNRESET:
        case EPIPE:
        case ECONNREFUSED: return StatusCode::kDisconnected;
        case EINVAL: return StatusCode::kInvalidArgument;
        case ENOTSUP: return StatusCode::kUnsupported;
        default: return StatusCode::kIo;
    }
}

}  // namespace

Status Status::from_errno(int err, const std::string& what) {
    return Status(code_for_errno(err), what + ": " + std::strerror(err));
}

Status& Status::prefix(const std::string& context) {
    if (!is_ok()) message_ = context + ": " + message_;
    return *this;
}

}  // namespace emask::drivers
