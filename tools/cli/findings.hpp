// verify's findings (verify::VerifyReport::findings) in --json: as check --json
// writes diagnostics.
#pragma once

#include <hrcplan/diagnostics.hpp>

#include <nlohmann/json.hpp>

#include <string>

namespace hrcplan::cli {

/// Diagnostics as check --json writes them: file, line, column, severity, code, message.
nlohmann::json diagnostics_json(const Diagnostics& ds, const std::string& file);

} // namespace hrcplan::cli
