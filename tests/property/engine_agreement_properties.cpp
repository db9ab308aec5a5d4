// The two model checkers must agree (issue 5): the core's explorer and SPIN on
// the exported Promela model give the same verdict on generated jobs, and, where
// every property holds, SPIN stores exactly the explorer's states of every
// scenario plus two (the model's state before its tables are set, and the one
// before the scenario is chosen): the same abstraction of the state
// (docs/verification.md#the-state-abstraction-both-engines-hash).
#include "generators.hpp"

#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/spin.hpp>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

namespace {

using namespace hrcplan;
using namespace hrcplan::testing;

RC_GTEST_PROP(EngineAgreement, SpinAndTheExplorerAgreeOnGeneratedJobs, ()) {
    if (verify::spin_missing())
        return; // reported by the unit test that requires SPIN
    GenOptions o;
    o.max_tasks = 12;
    o.feasible = true;
    o.recovery = true;
    o.recovery_every = 3;
    // shapes the first generator never made (issue 11): jobs without any `|`,
    // and recovery paths of every shape, one on the first task
    const int shape = *rc::gen::weightedElement<int>({{2, 0}, {1, 1}, {1, 2}});
    if (shape == 1) {
        o.choices = false;
        o.max_tasks = 8;
    }
    if (shape >= 1) {
        o.block_shapes = true;
        o.recover_first = true;
    }
    RC_TAG(shape == 0 ? "choices" : shape == 1 ? "no choice" : "recovery of every shape");
    GeneratedJob g = *gen_job(o);
    RC_PRE(!verify::promela_unsupported(g.job, 2));
    auto space = scenario_space(g.job, 8);
    RC_PRE(!space.empty());
    std::size_t states = 0;
    bool holds = true;
    for (const auto& s : space) {
        verify::ExploreOptions eo;
        eo.symmetry = false; // the abstraction's own count, which SPIN's matches
        eo.dead_tasks = false;
        auto r = verify::explore(g.job, s, eo);
        states += r.states;
        holds = holds && !r.violation;
    }
    verify::SpinOptions so;
    so.liveness = false; // the safety search decides; the liveness claims are checked on the models
    so.optimize = false; // small models: building pan.c costs more than searching
    auto spin = verify::spin_verify(g.job, space, so);
    RC_ASSERT(spin.complete);
    RC_TAG(holds ? "holds" : "fails");
    RC_ASSERT(spin.holds == holds);
    if (holds)
        RC_ASSERT(spin.states == states + 2);
}

} // namespace
