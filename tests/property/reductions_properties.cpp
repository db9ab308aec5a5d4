// The explorer's reductions and storage modes change how much it stores, never
// what it finds (issue 12): on generated jobs with interchangeable actors,
// recovery, optional actors and shared resources, symmetry reduction, hash
// compaction and worker threads give the same verdict, counterexamples of the
// same (shortest) length that replay in the core, and never more states.
#include <hrcplan/parse.hpp>
#include <hrcplan/verify/explore.hpp>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <string>
#include <vector>

namespace {

using namespace hrcplan;

// A job text whose robots (and, half the time, humans) are interchangeable: every
// task of theirs is by `any robot`/`any human`; a distinct human X, when there,
// is named.
std::string gen_symmetric_job() {
    const int robots = *rc::gen::inRange(2, 4);
    const bool robots_optional = *rc::gen::arbitrary<bool>();
    const int humans = *rc::gen::inRange(1, 3);
    const int top = *rc::gen::inRange(1, 3);
    const bool extra = *rc::gen::arbitrary<bool>();
    std::string t = "job \"sym\"\n";
    for (int h = 1; h <= humans; ++h)
        t += "actor H" + std::to_string(h) + " human levels 1.." + std::to_string(top) + "\n";
    if (extra)
        t += "actor X human optional\n";
    for (int r = 1; r <= robots; ++r)
        t += "actor R" + std::to_string(r) + " robot" + (robots_optional ? " optional" : "") + "\n";
    const int n = *rc::gen::inRange(2, 7);
    std::vector<bool> used(static_cast<std::size_t>(n), false);
    for (int i = 0; i < n; ++i) {
        const std::string id = "T" + std::to_string(i);
        const int who = *rc::gen::inRange(0, extra ? 5 : 4);
        const bool robot = who < 2;
        t += "task " + id + " \"t\" by " + (who == 4 ? "X" : robot ? "any robot" : "any human");
        if (i > 0) {
            const int a = *rc::gen::inRange(0, i), b = *rc::gen::inRange(0, i);
            const int shape = *rc::gen::inRange(0, 3);
            used[static_cast<std::size_t>(a)] = true;
            if (shape == 0 || a == b) {
                t += " after T" + std::to_string(a);
            } else {
                used[static_cast<std::size_t>(b)] = true;
                t += " after T" + std::to_string(a) + (shape == 1 ? " & T" : " | T") +
                     std::to_string(b);
            }
        }
        if (!robot && who != 4 && top > 1 && *rc::gen::inRange(0, 2) == 0)
            t += " level " + std::to_string(*rc::gen::inRange(1, top + 1));
        t += " duration " + std::to_string(*rc::gen::inRange(1, 4));
        if (*rc::gen::inRange(0, 4) == 0)
            t += " uses fixture";
        const int recovery = *rc::gen::inRange(0, 5);
        if (recovery == 1)
            t += " retries 1 {\n  restore {\n    task back \"b\" by any robot\n  }\n}";
        else if (recovery == 2)
            t += " {\n  correct {\n    task hand \"h\" by any human duration 2\n  }\n}";
        t += "\n";
    }
    std::string sinks;
    for (int i = 0; i < n; ++i)
        if (!used[static_cast<std::size_t>(i)])
            sinks += (sinks.empty() ? "" : " & ") + std::string("T") + std::to_string(i);
    return t + "task F \"f\" by any human after " + sinks + " final\n";
}

verify::ExploreOptions options(bool symmetry, bool compact, unsigned threads) {
    verify::ExploreOptions o;
    o.symmetry = symmetry;
    o.compact = compact;
    o.threads = threads;
    return o;
}

RC_GTEST_PROP(Reductions, ChangeWhatIsStoredNeverWhatIsFound, ()) {
    const std::string text = gen_symmetric_job();
    auto parsed = parse_job(text);
    RC_PRE(parsed.job.has_value());
    const Job& job = *parsed.job;
    auto space = scenario_space(job, 6);
    RC_PRE(!space.empty());
    const Scenario s = *rc::gen::elementOf(space);
    auto full = verify::explore(job, s, options(false, false, 1));
    auto sym = verify::explore(job, s, options(true, false, 1));
    auto compact = verify::explore(job, s, options(true, true, 1));
    auto threads = verify::explore(job, s, options(true, false, 2));
    RC_ASSERT(full.complete && sym.complete && compact.complete && threads.complete);
    RC_TAG(sym.symmetry_classes > 0 ? "symmetric actors" : "no symmetry");
    RC_TAG(full.violation ? "fails" : "holds");
    RC_CLASSIFY(sym.states < full.states, "symmetry merged states");
    RC_ASSERT(sym.states <= full.states);
    RC_ASSERT(compact.states ==
              sym.states); // a fingerprint collision in so few states: below 1e-30
    RC_ASSERT(threads.states == sym.states);
    RC_ASSERT(threads.transitions == sym.transitions);
    RC_ASSERT((full.finished > 0) == (sym.finished > 0));
    for (const auto* r : {&sym, &compact, &threads}) {
        RC_ASSERT(r->violation.has_value() == full.violation.has_value());
        if (!full.violation)
            continue;
        RC_ASSERT(r->violation->events.size() == full.violation->events.size());
        auto rep = verify::replay_events(job, s, r->violation->events, 2);
        RC_ASSERT(rep.fits);
    }
}

} // namespace
