// The JSON form of a BoardConfig, written into a session's metadata.json so
// that a recording says which board, devices, limits and calibration made it.
//
// The form mirrors the C++ structs (docs/firmware-config.md "JSON form"):
// resolved URLs, every value in the unit its key names, `"format":
// "emask-board-config"` and `"version": 1` at the top.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "emask/drivers/status.hpp"
#include "emask/firmware/board_config.hpp"

namespace emask::firmware {

inline constexpr int kBoardConfigJsonVersion = 1;

// Never fails: every value of a BoardConfig has a JSON form.
nlohmann::json board_config_to_json(const BoardConfig& config);

// Reads the form back: the URLs are parsed again (so the drivers' types are
// rebuilt from them) and validate_board_config() runs. Errors
// (kInvalidArgument), prefixed with `what` (e.g. "session 12 metadata.json"):
// "what: KEY: missing", "what: KEY: must be ...", a format or version other
// than this one's, and validate_board_config()'s.
drivers::Expected<BoardConfig> board_config_from_json(const nlohmann::json& json, const std::string& what);

}  // namespace emask::firmware
