#include "cli/findings.hpp"

namespace hrcplan::cli {

nlohmann::json diagnostics_json(const Diagnostics& ds, const std::string& file) {
    nlohmann::json array = nlohmann::json::array();
    for (const auto& d : ds.items())
        array.push_back({{"file", file},
                         {"line", d.pos.line},
                         {"column", d.pos.column},
                         {"severity", std::string(to_string(d.severity))},
                         {"code", d.code},
                         {"message", d.message}});
    return array;
}

} // namespace hrcplan::cli
