// SPIN on the corpus of job shapes (tests/jobs/shapes/): a test of its own
// executable, labelled model, since building 61 pan.c takes a minute and a half
// and needs no sanitizer (the explorer's side runs under them in shapes_test.cpp).
#include "test_util.hpp"

#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/spin.hpp>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

// SPIN on the exported model: the same verdict for every job it can export, and where every
// scenario holds, the explorer's unreduced count + 2 (docs/verification.md)
TEST(Shapes, SpinAgreesWithTheExplorerOnEveryShape) {
    std::size_t held = 0, broke = 0, unsupported = 0;
    for (const auto& file : jobs_in("tests/jobs/shapes")) {
        Job job = parse_ok(slurp(file));
        if (verify::promela_unsupported(job, 2)) { // nested recovery: the explorer alone
            ++unsupported;
            continue;
        }
        std::size_t states = 0;
        bool holds = true;
        for (const auto& s : scenario_space(job)) {
            // unreduced: the abstraction's own count, which SPIN's matches
            verify::ExploreOptions o;
            o.symmetry = false;
            o.dead_tasks = false;
            auto r = verify::explore(job, s, o);
            holds = holds && !r.violation;
            states += r.states;
        }
        verify::SpinOptions so;
        so.optimize = false;
        auto spin = verify::spin_verify(job, {}, so);
        ASSERT_TRUE(spin.complete || !spin.holds) << file << ": " << spin.note;
        EXPECT_EQ(spin.holds, holds) << file;
        if (holds && spin.holds) {
            ++held;
            EXPECT_EQ(spin.states, states + 2) << file;
        } else {
            ++broke;
        }
    }
    EXPECT_GT(held, 15u);
    EXPECT_GT(broke, 15u);
    EXPECT_LT(unsupported, 10u);
}

} // namespace
