// Helpers of the verdict tests (verdicts_test.cpp, abandon_test.cpp): the
// regression jobs of models/regressions/, and a simulation that must run.
#pragma once

#include "test_util.hpp"

#include <hrcplan/simulate.hpp>

#include <gtest/gtest.h>

#include <string>

namespace hrcplan::testing {

inline Job regression(const std::string& name) {
    return parse_ok(slurp(source_path("models/regressions/" + name + ".job")));
}

inline Simulation simulate_ok(const Job& job, const Scenario& s,
                              const SimulationScript& script = {}, StartOptions o = {}) {
    auto r = simulate(job, s, script, o);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return std::move(r).value();
}

} // namespace hrcplan::testing
