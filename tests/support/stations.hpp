// The stations job (issue 12): a line of stations worked by one operator H
// (levels 1..2) and an optional robot R. At each station k a robot way R<k>, a
// novice way N<k> and an expert way E<k> (level 2) are alternatives, then H or
// any human checks the station (S<k> after R<k> | N<k> | E<k>); the next station
// starts after the check. 4 scenarios; 4 * stations + 1 tasks (125 stations: 501).
#pragma once

#include <string>

namespace hrcplan::testing {

/// With `hard_station` (1-based), that station's novice way needs level 2 too,
/// so that without R at level 1 the final task cannot be reached.
inline std::string stations_job(int stations, int hard_station = 0) {
    std::string s = "job \"stations\"\n\nactor H human levels 1..2\nactor R robot optional\n\n";
    s += "task S0 \"Start the job\" by H\n";
    for (int k = 1; k <= stations; ++k) {
        std::string p = "S" + std::to_string(k - 1), n = std::to_string(k);
        s += "task R" + n + " \"Station " + n + ", robot\" by R after " + p +
             " duration 2 uses cell" + n + "\n";
        s += "task N" + n + " \"Station " + n + ", step by step\" by H after " + p +
             (k == hard_station ? " level 2" : "") + " duration 4\n";
        s += "task E" + n + " \"Station " + n + ", expert\" by H after " + p +
             " level 2 duration 3\n";
        s += "task S" + n + " \"Check station " + n + "\" by any human after R" + n + " | N" + n +
             " | E" + n + (k == stations ? " final" : "") + "\n";
    }
    return s;
}

} // namespace hrcplan::testing
