// A corpus of hand-written job shapes (tests/jobs/shapes/, README there): nested
// and wide ORs, shared tasks in branches, corrections mid-chain and of the final
// task, restore blocks on the first task, nested recovery, optional humans and
// robots, interchangeable actors, fixtures shared by lines, deliberately broken
// jobs. They were written by a reviewer trying to make the reductions change a
// verdict; on each, every reduction must find what the full search finds, and
// the explorer must agree with SPIN (shapes_spin_test.cpp).
#include "test_util.hpp"

#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/replay.hpp>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

verify::ExploreOptions options(bool reduce, int max_failures, bool compact = false,
                               unsigned threads = 1) {
    verify::ExploreOptions o;
    o.symmetry = reduce;
    o.dead_tasks = reduce;
    o.compact = compact;
    o.threads = threads;
    o.max_failures = max_failures;
    return o;
}

TEST(Shapes, TheCorpusIsThere) {
    EXPECT_GE(jobs_in("tests/jobs/shapes").size(), 60u);
}

// every scenario, budgets 1 to 3: the same verdict, property and counterexample
// length with the reductions (exact, and compact on two threads) as without, a
// counterexample that replays in the core, and never more states in a complete search
TEST(Shapes, EveryReductionFindsWhatTheFullSearchFinds) {
    std::size_t compared = 0, violated = 0, reduced = 0;
    for (const auto& file : jobs_in("tests/jobs/shapes")) {
        Job job = parse_ok(slurp(file));
        for (const auto& s : scenario_space(job))
            for (int k : {1, 2, 3}) {
                const std::string where =
                    file + ", " + describe(job, s) + ", K " + std::to_string(k);
                auto full = verify::explore(job, s, options(false, k));
                ASSERT_TRUE(full.complete) << where;
                for (const auto& o : {options(true, k), options(true, k, true, 2)}) {
                    auto r = verify::explore(job, s, o);
                    ++compared;
                    ASSERT_TRUE(r.complete) << where;
                    ASSERT_EQ(r.violation.has_value(), full.violation.has_value()) << where;
                    if (!full.violation) { // a search that stops at a violation counts
                        EXPECT_LE(r.states, full.states) << where; // what it met by then
                        reduced += r.states < full.states ? 1 : 0;
                        continue;
                    }
                    ++violated;
                    EXPECT_EQ(r.violation->property, full.violation->property) << where;
                    EXPECT_EQ(r.violation->events.size(), full.violation->events.size()) << where;
                    auto rep = verify::replay_events(job, s, r.violation->events, k);
                    EXPECT_TRUE(rep.fits) << where;
                }
            }
    }
    // the corpus exercises both outcomes, and the reductions do something on it
    EXPECT_GT(violated, 400u);
    EXPECT_GT(compared - violated, 400u);
    EXPECT_GT(reduced, 300u);
}

} // namespace
