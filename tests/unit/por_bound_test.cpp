// The measurement of what a partial-order reduction could save (tests/support/
// por_bound.hpp, docs/verification.md): on jobs small enough to count by hand, which
// pairs of moves commute, which states no persistent set can reduce, and how many
// moves a persistent set could leave out.
#include "lines.hpp"
#include "por_bound.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

PorBound measure(const std::string& text, int k, bool symmetry = false,
                 bool static_relation = false) {
    Job job = parse_ok(text);
    verify::ExploreOptions o;
    o.max_failures = k;
    o.symmetry = symmetry;
    PorBound total = por_bound_job(job, o, 100000, static_relation);
    EXPECT_TRUE(total.complete && !total.violated);
    return total;
}

// Two robots, each with a task of its own: the two completions commute, and a
// persistent set of one of them would do.
TEST(PorBound, CompletionsOfTasksOfTheirOwnCommute) {
    auto b = measure(R"(job "own"
actor R1 robot
actor R2 robot
task A "a" by R1
task B "b" by R2
task F "f" by R1 after A & B final
)",
                     0);
    EXPECT_EQ(b.branching, 1u); // A and B running, nothing else ever branches
    EXPECT_EQ(b.pairs, 1u);
    EXPECT_EQ(b.commuting, 1u);
    EXPECT_EQ(b.irreducible, 0u);
    EXPECT_EQ(b.skippable, 1u);
}

// Two robots by `any robot`, a third task waiting: whichever finishes first takes C.
// The orders end in different states (unless the robots are interchangeable and the
// key forgets who is who), so there no persistent set leaves either move out.
TEST(PorBound, ACompletionThatFreesTheActorOfAWaitingTaskDoesNotCommute) {
    const char* job = R"(job "race"
actor R1 robot
actor R2 robot
task A "a" by any robot
task B "b" by any robot
task C "c" by any robot
task F "f" by any robot after A & B & C final
)";
    auto b = measure(job, 0);
    // branching: A and B running (the race), then C with B, or C with A (these
    // commute: only F waits, and it waits for all three)
    EXPECT_EQ(b.branching, 3u);
    EXPECT_EQ(b.pairs, 3u);
    EXPECT_EQ(b.commuting, 2u);
    EXPECT_EQ(b.irreducible, 1u); // the race
    EXPECT_EQ(b.skippable, 2u);
    auto sym = measure(job, 0, true); // symmetry: C on R1 or on R2 is one state
    EXPECT_EQ(sym.irreducible, 0u);
    EXPECT_EQ(sym.commuting, sym.pairs);
}

// A failure and the completion of the other line's task commute while the budget
// lasts; two failures at the last unit of the budget do not (either disables the other).
TEST(PorBound, TheFailureBudgetCouplesFailures) {
    const char* job = R"(job "budget"
actor R1 robot
actor R2 robot
task A "a" by R1 retries 1
task B "b" by R2 retries 1
task F "f" by R1 after A & B final
)";
    auto one = measure(job, 1);
    auto two = measure(job, 2);
    EXPECT_GT(one.pairs, one.commuting);
    // with K = 2 the first two failures commute too: strictly more pairs commute
    EXPECT_GT(static_cast<double>(two.commuting) / static_cast<double>(two.pairs),
              static_cast<double>(one.commuting) / static_cast<double>(one.pairs));
}

// The issue's jobs (shared actors) against lines with actors of their own: the
// shared actors leave far fewer commuting pairs.
TEST(PorBound, SharedActorsLeaveLessToReduceThanActorsOfTheirOwn) {
    auto shared = measure(lines_job(2, 2), 0);
    auto own = measure(dedicated_lines_job(2, 2), 0);
    ASSERT_GT(shared.branching, 0u);
    ASSERT_GT(own.branching, 0u);
    const double shared_irreducible =
        static_cast<double>(shared.irreducible) / static_cast<double>(shared.branching);
    const double own_irreducible =
        static_cast<double>(own.irreducible) / static_cast<double>(own.branching);
    EXPECT_GT(shared_irreducible, own_irreducible);
    EXPECT_EQ(own.irreducible, 0u); // K = 0: every pair of lines commutes
}

// A static relation must hold wherever both moves are enabled: the best one commutes
// no pair that fails to commute somewhere, so it reduces less than each state's own
// commuting pairs would. On the issue's shared-actor lines it is much less.
TEST(PorBound, AStaticRelationReducesNoMoreThanEachStateWould) {
    const std::string job = lines_job(2, 2);
    auto each = measure(job, 2);
    auto best = measure(job, 2, false, true);
    EXPECT_EQ(best.states, each.states);
    EXPECT_EQ(best.pairs, each.pairs);
    EXPECT_LT(best.commuting, each.commuting);
    EXPECT_GT(best.irreducible, each.irreducible);
    EXPECT_LT(best.skippable, each.skippable);
    // lines with actors of their own, no failures: every pair of lines commutes
    // everywhere, so the static relation loses nothing
    auto own = measure(dedicated_lines_job(2, 2), 0);
    auto own_best = measure(dedicated_lines_job(2, 2), 0, false, true);
    EXPECT_EQ(own_best.commuting, own.commuting);
    EXPECT_EQ(own_best.skippable, own.skippable);
}

} // namespace
