// Jobs of L parallel lines x S stations, the shape of issue 12's measurements and
// of verify_bench: at each station a robot way by `any robot` with a restore path,
// a novice way and an expert way by `any human`, then a check; two humans and two
// robots, one of each optional (12 scenarios). `identical` makes the two robots
// interchangeable (both mandatory), so that symmetry reduction applies.
#pragma once

#include <string>

namespace hrcplan::testing {

inline std::string lines_job(int lines, int stations, bool identical = false) {
    std::string t =
        "job \"stations-" + std::to_string(lines) + "x" + std::to_string(stations) + "\"\n";
    t += "actor H1 human levels 1..2\nactor H2 human optional levels 1..2\n";
    t += identical ? "actor R1 robot\nactor R2 robot\n"
                   : "actor R1 robot\nactor R2 robot optional\n";
    t += "task Start \"Start\" by any human\n";
    std::string final_after;
    for (int l = 1; l <= lines; ++l) {
        std::string prev = "Start";
        for (int s = 1; s <= stations; ++s) {
            const std::string n = std::to_string(l) + "_" + std::to_string(s);
            t += "task R" + n + " \"Robot way\" by any robot after " + prev +
                 " duration 2 retries 1 {\n  restore {\n    task back \"Back off\" by any robot "
                 "duration 1\n  }\n}\n";
            t += "task N" + n + " \"Novice way\" by any human after " + prev + " duration 3\n";
            t += "task E" + n + " \"Expert way\" by any human after " + prev +
                 " level 2 duration 2\n";
            t += "task C" + n + " \"Check\" by any human after R" + n + " | N" + n + " | E" + n +
                 " duration 1\n";
            prev = "C" + n;
        }
        final_after += (l > 1 ? " & " : "") + prev;
    }
    return t + "task F \"Finish\" by any human after " + final_after + " final\n";
}

// The same stations, but each line with actors of its own: robot Rl and operator Hl
// (levels 1..2) by name, none optional (2^L scenarios). Lines then touch each
// other only through the start, the finish and the failure budget: the shape where
// a partial-order reduction has the most to work with (tests/support/por_bound.hpp).
inline std::string dedicated_lines_job(int lines, int stations) {
    std::string t =
        "job \"dedicated-" + std::to_string(lines) + "x" + std::to_string(stations) + "\"\n";
    for (int l = 1; l <= lines; ++l) {
        const std::string n = std::to_string(l);
        t += "actor H" + n + " human levels 1..2\n";
        t += "actor R" + n + " robot\n";
    }
    t += "task Start \"Start\" by H1\n";
    std::string final_after;
    for (int l = 1; l <= lines; ++l) {
        const std::string h = "H" + std::to_string(l), r = "R" + std::to_string(l);
        std::string prev = "Start";
        for (int s = 1; s <= stations; ++s) {
            const std::string n = std::to_string(l) + "_" + std::to_string(s);
            t += "task R" + n + " \"Robot way\" by " + r + " after " + prev +
                 " retries 1 {\n  restore {\n    task back \"Back off\" by " + r + "\n  }\n}\n";
            t += "task N" + n + " \"Novice way\" by " + h + " after " + prev + "\n";
            t += "task E" + n + " \"Expert way\" by " + h + " after " + prev + " level 2\n";
            t += "task C" + n + " \"Check\" by " + h + " after R" + n + " | N" + n + " | E" + n +
                 "\n";
            prev = "C" + n;
        }
        final_after += (l > 1 ? " & " : "") + prev;
    }
    return t + "task F \"Finish\" by H1 after " + final_after + " final\n";
}

} // namespace hrcplan::testing
