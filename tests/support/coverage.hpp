// Properties that must meet the case they are about (issue 16). RapidCheck reports
// how often a tag occurred (RC_CLASSIFY) but never fails on it; a property run
// with check_covering fails when its interesting case occurred in fewer than
// `min_fraction` of its runs, so that a generator that drifts away from the states
// where the invariant bites is noticed. Every run's figure is printed as
//   coverage: NAME: WHAT in HITS of RUNS runs (P%)
// which docs/mutation.md quotes.
#pragma once

#include <gtest/gtest.h>
#include <rapidcheck.h>

#include <cstdio>
#include <string>

namespace hrcplan::testing {

/// Runs `property` (a callable returning whether its run met the interesting
/// case) as a RapidCheck property inside a gtest TEST.
template <class F>
void check_covering(const std::string& name, const std::string& what, F property,
                    double min_fraction = 0.10) {
    int runs = 0, hits = 0;
    bool ok = rc::check(name, [&] {
        ++runs;
        bool hit = property();
        if (hit)
            ++hits;
        RC_CLASSIFY(hit, what);
    });
    EXPECT_TRUE(ok) << name;
    if (!ok)
        return;
    double fraction = runs > 0 ? static_cast<double>(hits) / runs : 0.0;
    std::printf("coverage: %s: %s in %d of %d runs (%.0f%%)\n", name.c_str(), what.c_str(), hits,
                runs, 100.0 * fraction);
    std::fflush(stdout);
    ::testing::Test::RecordProperty("coverage", std::to_string(hits) + "/" + std::to_string(runs));
    EXPECT_GE(fraction, min_fraction)
        << name << ": " << what << " occurred in only " << hits << " of " << runs
        << " runs; the generators no longer reach the case this property is about";
}

} // namespace hrcplan::testing
