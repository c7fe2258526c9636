// ${NAME} / ${NAME:-default} expansion, as emask-sim does it for the same
// board files (tests/sim/app/sim_config.cpp), so both read identical paths.
#include <cstdlib>
#include <optional>

#include "emask/firmware/board_config.hpp"

namespace emask::firmware {

using drivers::Status;
using drivers::StatusCode;

drivers::Expected<std::string> expand_env(std::string_view text, std::string_view what) {
    std::string out;
    std::size_t i = 0;
    while (i < text.size()) {
        if (text[i] != '$' || i + 1 >= text.size() || text[i + 1] != '{') {
            out.push_back(text[i++]);
            continue;
        }
        const std::size_t close = text.find('}', i + 2);
        if (close == std::string_view::npos)
            return Status(StatusCode::kInvalidArgument,
                          std::string(what) + ": unterminated ${ in '" + std::string(text) + "'");
        const std::string_view inner = text.substr(i + 2, close - i - 2);
        std::string_view name = inner;
        std::optional<std::string_view> fallback;
        if (const auto dash = inner.find(":-"); dash != std::string_view::npos) {
            name = inner.substr(0, dash);
            fallback = inner.substr(dash + 2);
        }
        if (name.empty())
            return Status(StatusCode::kInvalidArgument, std::string(what) + ": empty variable name in ${}");
        const char* value = std::getenv(std::string(name).c_str());
        if (value != nullptr && *value != '\0')
            out += value;
        else if (fallback)
            out += *fallback;
        else
            return Status(StatusCode::kInvalidArgument, std::string(what) + ": environment variable " +
                                                            std::string(name) + " is not set (and ${" +
                                                            std::string(name) + "} has no :-default)");
        i = close + 1;
    }
    return out;
}

}  // namespace emask::firmware
