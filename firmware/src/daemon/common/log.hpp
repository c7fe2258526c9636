// Structured logs for emaskd: one line per event, `event=NAME key=value ...`
// (logfmt), written to stderr with a single write(2) so lines from several
// threads never interleave. Under systemd (JOURNAL_STREAM set) each line
// starts with the sd-daemon priority prefix "<N>" so journald files it at
// the right level and adds its own timestamp; on a terminal the line starts
// with the monotonic time in seconds instead.
//
//   log_info("state", {{"from", "idle"}, {"to", "scanning"}, {"why", "start-scan"}});
//   -> <6>event=state from=idle to=scanning why=start-scan
//
// Values with spaces, '=' or quotes are quoted and escaped. Logging
// allocates: it is for state changes, faults and session events, never for
// per-frame work (the frame path counts instead and the control loop logs
// the counters).
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>

namespace emask::firmware::daemon {

enum class LogLevel : std::uint8_t { kError = 3, kWarning = 4, kNotice = 5, kInfo = 6, kDebug = 7 };

struct LogField {
    std::string_view key;
    std::string value;
    LogField(std::string_view k, std::string_view v) : key(k), value(v) {}
    LogField(std::string_view k, const char* v) : key(k), value(v ? v : "") {}
    LogField(std::string_view k, const std::string& v) : key(k), value(v) {}
    LogField(std::string_view k, bool v) : key(k), value(v ? "true" : "false") {}
    LogField(std::string_view k, int v) : key(k), value(std::to_string(v)) {}
    LogField(std::string_view k, long v) : key(k), value(std::to_string(v)) {}
    LogField(std::string_view k, long long v) : key(k), value(std::to_string(v)) {}
    LogField(std::string_view k, unsigned v) : key(k), value(std::to_string(v)) {}
    LogField(std::string_view k, unsigned long v) : key(k), value(std::to_string(v)) {}
    LogField(std::string_view k, unsigned long long v) : key(k), value(std::to_string(v)) {}
    LogField(std::string_view k, double v);
};

// The formatted line without prefix or newline (for tests).
std::string format_log_line(std::string_view event, std::initializer_list<LogField> fields);

void log_event(LogLevel level, std::string_view event, std::initializer_list<LogField> fields = {});

// Lines below this level are not written (default kInfo; EMASK_LOG_LEVEL=debug|info|notice|warning|error).
void set_log_level(LogLevel level) noexcept;

inline void log_error(std::string_view e, std::initializer_list<LogField> f = {}) {
    log_event(LogLevel::kError, e, f);
}
inline void log_warning(std::string_view e, std::initializer_list<LogField> f = {}) {
    log_event(LogLevel::kWarning, e, f);
}
inline void log_notice(std::string_view e, std::initializer_list<LogField> f = {}) {
    log_event(LogLevel::kNotice, e, f);
}
inline void log_info(std::string_view e, std::initializer_list<LogField> f = {}) {
    log_event(LogLevel::kInfo, e, f);
}
inline void log_debug(std::string_view e, std::initializer_list<LogField> f = {}) {
    log_event(LogLevel::kDebug, e, f);
}

}  // namespace emask::firmware::daemon
