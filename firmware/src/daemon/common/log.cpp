#include "daemon/common/log.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "emask/drivers/clock.hpp"

namespace emask::firmware::daemon {
namespace {

LogLevel initial_level() noexcept {
    const char* env = std::getenv("EMASK_LOG_LEVEL");
    if (env == nullptr) return LogLevel::kInfo;
    const std::string_view v(env);
    if (v == "debug") return LogLevel::kDebug;
    if (v == "notice") return LogLevel::kNotice;
    if (v == "warning") return LogLevel::kWarning;
    if (v == "error") return LogLevel::kError;
    return LogLevel::kInfo;
}

std::atomic<int>& level_threshold() {
    static std::atomic<int> level{static_cast<int>(initial_level())};
    return level;
}

bool needs_quotes(std::string_view value) {
    if (value.empty()) return true;
    for (char c : value) {
        if (c == ' ' || c == '=' || c == '"' || c == '\\' || static_cast<unsigned char>(c) < 0x20)
            return true;
    }
    return false;
}

void append_value(std::string& out, std::string_view value) {
    if (!needs_quotes(value)) {
        out += value;
        return;
    }
    out += '"';
    for (char c : value) {
        switch (c) {
            case '"': out += "\\\""; break;
            case '\\': out += "\\\\"; break;
            case '\n': out += "\\n"; break;
            case '\t': out += "\\t"; break;
            default:
                if (static_cast<unsigned char>(c) < 0x20) {
                    char hex[8];
                    std::snprintf(hex, sizeof hex, "\\x%02x",
                                  static_cast<unsigned>(static_cast<unsigned char>(c)));
                    out += hex;
                } else {
                    out += c;
                }
        }
    }
    out += '"';
}

}  // namespace

LogField::LogField(std::string_view k, double v) : key(k) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.6g", v);
    value = buffer;
}

std::string format_log_line(std::string_view event, std::initializer_list<LogField> fields) {
    std::string line = "event=";
    append_value(line, event);
    for (const LogField& field : fields) {
        line += ' ';
        line += field.key;
        line += '=';
        append_value(line, field.value);
    }
    return line;
}

void set_log_level(LogLevel level) noexcept { level_threshold().store(static_cast<int>(level)); }

void log_event(LogLevel level, std::string_view event, std::initializer_list<LogField> fields) {
    if (static_cast<int>(level) > level_threshold().load(std::memory_order_relaxed)) return;
    // Under systemd stderr is a journal stream: the "<N>" prefix sets the
    // priority (sd-daemon(3)). Elsewhere the monotonic time is more useful.
    static const bool journal = std::getenv("JOURNAL_STREAM") != nullptr;
    std::string line;
    if (journal) {
        line = "<" + std::to_string(static_cast<int>(level)) + ">";
    } else {
        const drivers::MonotonicUs now = drivers::monotonic_now_us();
        char stamp[40];
        std::snprintf(stamp, sizeof stamp, "t=%llu.%06llu ", static_cast<unsigned long long>(now / 1000000U),
                      static_cast<unsigned long long>(now % 1000000U));
        line = stamp;
        static constexpr const char* kNames[] = {"", "", "", "error", "warning", "notice", "info", "debug"};
        line += "level=";
        line += kNames[static_cast<int>(level)];
        line += ' ';
    }
    line += format_log_line(event, fields);
    line += '\n';
    // One write per line: atomic for lines up to PIPE_BUF on pipes, and the
    // journal stream is a socket, which keeps whole writes together.
    std::size_t done = 0;
    while (done < line.size()) {
        const ssize_t n = ::write(STDERR_FILENO, line.data() + done, line.size() - done);
        if (n <= 0) break;
        done += static_cast<std::size_t>(n);
    }
}

}  // namespace emask::firmware::daemon
