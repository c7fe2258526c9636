#include "daemon/storage/session_recorder.hpp"

#include <string>
#include <utility>

#include "daemon/common/log.hpp"
#include "emask/drivers/png.hpp"
#include "emask/protocol/crc32.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;

namespace {

const char* kind_name(SessionKind kind) noexcept { return kind == SessionKind::kTrack ? "track" : "scan"; }

// The bytes a PngBuffer's rows reach: stride * (height - 1) + one row.
std::uint64_t bytes_needed(const PngBuffer& image) noexcept {
    if (image.width_px == 0 || image.height_px == 0) return 0;
    const std::uint64_t per_pixel = image.pixel == drivers::PngPixel::kRgb8     ? 3
                                    : image.pixel == drivers::PngPixel::kGray16 ? 2
                                                                                : 1;
    return static_cast<std::uint64_t>(image.stride_bytes) * (image.height_px - 1) +
           per_pixel * image.width_px;
}

}  // namespace

SessionRecorder::SessionRecorder(SessionStore& store, StorageCounters& counters, EventOutbox& events)
    : store_(store), counters_(counters), events_(events) {}

bool SessionRecorder::begin(SessionKind kind, nlohmann::json metadata) {
    auto writer = store_.begin_session(kind, std::move(metadata));
    if (!writer) {
        session_id_ = 0;
        const std::string message = writer.error().message();
        counters_.set_last_error(message);
        log_error("storage_begin_failed", {{"kind", kind_name(kind)}, {"error", message}});
        post(StorageEvent::Kind::kSessionBeginFailed, to_result_code(writer.error().code), message);
        return false;
    }
    session_id_ = writer->id();
    writer_.emplace(std::move(*writer));
    open_id_.store(session_id_, std::memory_order_release);
    failure_posted_ = false;
    session_failures_ = 0;
    log_info("storage_session_begun",
             {{"session", static_cast<unsigned long>(session_id_)}, {"kind", kind_name(kind)}});
    post(StorageEvent::Kind::kSessionBegun, hid::ResultCode::kOk, {});
    return true;
}

void SessionRecorder::refuse_nested_begin() {
    const std::string message = "session " + std::to_string(session_id_) + " is still open";
    log_error("storage_begin_failed", {{"error", message}});
    // session_id stays 0 in the event: it is not about the open session.
    StorageEvent event;
    event.kind = StorageEvent::Kind::kSessionBeginFailed;
    event.code = hid::ResultCode::kBusy;
    event.message = message;
    events_.post(event);
}

void SessionRecorder::append(std::string_view name, protocol::ByteSpan text) {
    if (!writer_) {
        counters_.records_refused.fetch_add(1, std::memory_order_relaxed);
        return;
    }
    const StoreStatus status = writer_->append(name, text);
    if (!status) return write_failed(status.error(), "append");
    // The map node exists after the first append (the CSV header), so
    // steady-state appends do not allocate.
    auto sum = sums_.find(name);
    if (sum == sums_.end()) sum = sums_.emplace(std::string(name), FileSum{}).first;
    sum->second.bytes += text.size();
    sum->second.crc32 = protocol::crc32_update(sum->second.crc32, text);
    counters_.records_appended.fetch_add(1, std::memory_order_relaxed);
    counters_.record_bytes.fetch_add(text.size(), std::memory_order_relaxed);
}

void SessionRecorder::write_file(const std::string& name, protocol::ByteSpan bytes) {
    if (!writer_) {
        counters_.write_failures.fetch_add(1, std::memory_order_relaxed);
        log_warning("storage_write_dropped", {{"file", name}, {"why", "no session open"}});
        return;
    }
    const StoreStatus status = writer_->write_file(name, bytes);
    if (!status) return write_failed(status.error(), "write_file");
    sums_[name] = FileSum{bytes.size(), protocol::crc32(bytes)};
    counters_.files_written.fetch_add(1, std::memory_order_relaxed);
}

void SessionRecorder::write_png(const std::string& name, const PngBuffer& image) {
    if (!writer_) return write_file(name, {});  // counted and logged as a dropped write
    if (image.pixels.size() < bytes_needed(image)) {
        StoreError error{StoreErrorCode::kInvalidArgument, session_id_, name, 0,
                         "png: " + std::to_string(image.pixels.size()) + " pixel bytes, " +
                             std::to_string(image.width_px) + "x" + std::to_string(image.height_px) +
                             " needs " + std::to_string(bytes_needed(image))};
        return write_failed(error, "write_png");
    }
    auto encoded = drivers::encode_png(drivers::PngImage{image.pixels.data(), image.width_px, image.height_px,
                                                         image.stride_bytes, image.pixel});
    if (!encoded) {
        StoreError error{StoreErrorCode::kInvalidArgument, session_id_, name, 0, encoded.status().message()};
        return write_failed(error, "write_png");
    }
    write_file(name, *encoded);
}

void SessionRecorder::set_metadata(nlohmann::json metadata) {
    if (!writer_) return;
    const StoreStatus status = writer_->set_metadata(std::move(metadata));
    if (!status) write_failed(status.error(), "set_metadata");
}

void SessionRecorder::apply_final_metadata(nlohmann::json final_metadata) {
    if (final_metadata.is_null()) return;
    if (final_metadata.is_object() && sums_.find("metadata.json") == sums_.end()) {
        nlohmann::json files = nlohmann::json::object();
        for (const auto& [name, sum] : sums_) files[name] = {{"bytes", sum.bytes}, {"crc32", sum.crc32}};
        nlohmann::json document = final_metadata;
        document["files"] = std::move(files);
        const std::string text = document.dump(2) + "\n";
        write_file("metadata.json",
                   protocol::ByteSpan(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
    }
    set_metadata(std::move(final_metadata));
}

void SessionRecorder::commit(nlohmann::json final_metadata) {
    if (!writer_) return;
    apply_final_metadata(std::move(final_metadata));
    auto report = writer_->commit();
    if (!report) {
        write_failed(report.error(), "commit", /*always=*/true);
        abandon("commit failed: " + report.error().message(), nullptr);
        return;
    }
    const SessionInfo& info = report->session;
    std::string summary =
        std::to_string(info.files.size()) + " files, " + std::to_string(info.total_bytes()) + " bytes";
    if (!report->retention.removed.empty())
        summary += ", retention removed " + std::to_string(report->retention.removed.size()) + " sessions";
    log_info("storage_session_committed",
             {{"session", static_cast<unsigned long>(session_id_)},
              {"files", static_cast<unsigned long>(info.files.size())},
              {"bytes", static_cast<unsigned long long>(info.total_bytes())},
              {"write_failures", static_cast<unsigned long long>(session_failures_)}});
    post(StorageEvent::Kind::kSessionCommitted, hid::ResultCode::kOk, std::move(summary));
    close_session();
}

void SessionRecorder::abandon(std::string_view reason, nlohmann::json final_metadata) {
    if (!writer_) return;
    apply_final_metadata(std::move(final_metadata));
    auto info = writer_->abandon(reason);
    if (!info) {
        // The session stays in .incoming: the next open() recovers it as incomplete.
        const std::string message = info.error().message();
        counters_.write_failures.fetch_add(1, std::memory_order_relaxed);
        counters_.set_last_error(message);
        log_error("storage_abandon_failed",
                  {{"session", static_cast<unsigned long>(session_id_)}, {"error", message}});
        post(StorageEvent::Kind::kSessionAbandoned, to_result_code(info.error().code), message);
    } else {
        log_notice("storage_session_abandoned",
                   {{"session", static_cast<unsigned long>(session_id_)},
                    {"reason", reason},
                    {"bytes", static_cast<unsigned long long>(info->total_bytes())},
                    {"write_failures", static_cast<unsigned long long>(session_failures_)}});
        post(StorageEvent::Kind::kSessionAbandoned, hid::ResultCode::kOk, std::string(reason));
    }
    close_session();
}

void SessionRecorder::write_failed(const StoreError& error, std::string_view what, bool always) {
    counters_.write_failures.fetch_add(1, std::memory_order_relaxed);
    ++session_failures_;
    const std::string message = error.message();
    counters_.set_last_error(message);
    if (failure_posted_ && !always) return;  // counted; the first failure was logged and posted
    failure_posted_ = true;
    log_error("storage_write_failed",
              {{"session", static_cast<unsigned long>(session_id_)}, {"op", what}, {"error", message}});
    post(StorageEvent::Kind::kWriteFailed, to_result_code(error.code), message);
}

void SessionRecorder::post(StorageEvent::Kind kind, hid::ResultCode code, std::string message) {
    StorageEvent event;
    event.kind = kind;
    event.session_id = session_id_;
    event.code = code;
    event.message = std::move(message);
    events_.post(event);
}

void SessionRecorder::close_session() {
    writer_.reset();
    sums_.clear();
    open_id_.store(0, std::memory_order_release);
}

}  // namespace emask::firmware::daemon
