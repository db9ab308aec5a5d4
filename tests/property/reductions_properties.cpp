// The explorer's reductions and storage modes change how much it stores, never
// what it finds (issue 12): on generated jobs with interchangeable actors,
// recovery, optional actors and shared resources, symmetry reduction, the
// dead-task reduction, hash compaction and worker threads give the same verdict,
// counterexamples of the same (shortest) length that replay in the core, and never
// more states. The dead-task reduction is a quotient: the keys it gives the states
// of the full search are exactly the states it searches, end states included.
#include "../../verify/search.hpp"

#include <hrcplan/parse.hpp>
#include <hrcplan/verify/explore.hpp>

#include <map>
#include <set>
#include <tuple>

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

// A generated job that parses, and one of its scenarios (discarded otherwise).
struct Generated {
    std::string text;
    Job job;
    Scenario scenario;
};
Generated generated_case() {
    std::string text = gen_symmetric_job();
    auto parsed = parse_job(text);
    RC_PRE(parsed.job.has_value());
    auto space = scenario_space(*parsed.job, 6);
    RC_PRE(!space.empty());
    const Scenario s = *rc::gen::elementOf(space);
    return {std::move(text), *parsed.job, s};
}

verify::ExploreOptions options(bool symmetry, bool compact, unsigned threads,
                               bool dead_tasks = false) {
    verify::ExploreOptions o;
    o.symmetry = symmetry;
    o.dead_tasks = dead_tasks;
    o.compact = compact;
    o.threads = threads;
    return o;
}

RC_GTEST_PROP(Reductions, ChangeWhatIsStoredNeverWhatIsFound, ()) {
    const Generated g = generated_case();
    const Job& job = g.job;
    const Scenario& s = g.scenario;
    auto full = verify::explore(job, s, options(false, false, 1));
    auto sym = verify::explore(job, s, options(true, false, 1));
    auto compact = verify::explore(job, s, options(true, true, 1));
    auto threads = verify::explore(job, s, options(true, false, 2));
    auto dead = verify::explore(job, s, options(false, false, 1, true));
    auto both = verify::explore(job, s, options(true, true, 2, true));
    RC_ASSERT(full.complete && sym.complete && compact.complete && threads.complete &&
              dead.complete && both.complete);
    RC_CLASSIFY(dead.states < full.states, "dead tasks merged states");
    RC_ASSERT(dead.states <= full.states);
    RC_ASSERT(both.states <= dead.states);
    RC_ASSERT((full.finished > 0) == (dead.finished > 0));
    RC_TAG(sym.symmetry_classes > 0 ? "symmetric actors" : "no symmetry");
    RC_TAG(full.violation ? "fails" : "holds");
    RC_CLASSIFY(sym.states < full.states, "symmetry merged states");
    RC_ASSERT(sym.states <= full.states);
    RC_ASSERT(compact.states ==
              sym.states); // a fingerprint collision in so few states: below 1e-30
    // a complete search meets the same states with any number of workers; one that
    // stops at a violation counts what it met by then, which other workers may have
    // gone past (seed 7696647549076239375: 202 states against 197), so there only the
    // violation and its depth must agree (below)
    if (!sym.violation) {
        RC_ASSERT(threads.states == sym.states);
        RC_ASSERT(threads.transitions == sym.transitions);
    } else {
        RC_ASSERT(threads.max_depth == sym.max_depth);
        RC_ASSERT(threads.violation->property == sym.violation->property);
    }
    RC_ASSERT((full.finished > 0) == (sym.finished > 0));
    for (const auto* r : {&sym, &compact, &threads, &dead, &both}) {
        RC_ASSERT(r->violation.has_value() == full.violation.has_value());
        if (!full.violation)
            continue;
        RC_ASSERT(r->violation->events.size() == full.violation->events.size());
        auto rep = verify::replay_events(job, s, r->violation->events, 2);
        RC_ASSERT(rep.fits);
    }
}

// The dead-task reduction is the quotient of the full state graph: every state of the
// full search, keyed as the reduction keys it, is a state the reduced search stores,
// and every state it stores is one of them; so are the end states (finished or
// blocked). Without violations only: a search that stops at one sees a prefix.
RC_GTEST_PROP(Reductions, DeadTasksAreAQuotient, ()) {
    const Generated g = generated_case();
    const std::string& text = g.text;
    const Job& job = g.job;
    const Scenario& s = g.scenario;
    verify::search::Packer reduced(job, false, false, true);
    auto keyed = [&](std::set<std::vector<std::uint32_t>>& all,
                     std::set<std::vector<std::uint32_t>>& ends) {
        return [&](const State& st) {
            std::vector<std::uint32_t> key;
            reduced.pack(st, key);
            bool running = false;
            for (NodeId x = 0; x < st.node_count(); ++x)
                running = running || st.status(x) == Status::running;
            if (!running)
                ends.insert(key);
            all.insert(std::move(key));
        };
    };
    std::set<std::vector<std::uint32_t>> full_all, full_ends, dead_all, dead_ends;
    auto o = options(false, false, 1);
    o.visit = keyed(full_all, full_ends);
    auto full = verify::explore(job, s, o);
    auto od = options(false, false, 1, true);
    od.visit = keyed(dead_all, dead_ends);
    auto dead = verify::explore(job, s, od);
    RC_PRE(!full.violation);
    RC_ASSERT(!dead.violation);
    RC_TAG(dead.states < full.states ? "merged" : "nothing dead to merge");
    RC_ASSERT(dead.states == dead_all.size()); // the visitor sees every stored state
    RC_LOG() << text << "\n" << describe(job, s) << "\n";
    RC_ASSERT(full_all == dead_all);
    RC_ASSERT(full_ends == dead_ends);
    RC_ASSERT(dead.finished <= full.finished);
    RC_ASSERT((dead.finished > 0) == (full.finished > 0));
}

// The bisimulation itself: states of the full search that the dead-task reduction
// keys alike have moves to successors it keys alike, and meet the same violation.
RC_GTEST_PROP(Reductions, DeadTasksMergeOnlyBisimilarStates, ()) {
    const Generated g = generated_case();
    const Job& job = g.job;
    const Scenario& s = g.scenario;
    verify::search::Packer reduced(job, false, false, true);
    std::map<std::vector<std::uint32_t>, std::vector<State>> groups;
    auto o = options(false, false, 1);
    o.max_states = 20000;
    o.visit = [&](const State& st) {
        std::vector<std::uint32_t> key;
        reduced.pack(st, key);
        auto& g = groups[key];
        if (g.size() < 4)
            g.push_back(st);
    };
    (void)verify::explore(job, s, o);
    const verify::ExploreOptions eo; // K = 2, as the search above
    auto next = [&](const State& st) {
        std::set<std::vector<std::uint32_t>> out;
        std::size_t finished = 0;
        std::atomic<std::size_t> transitions{0};
        auto found = verify::search::expand_state(job, s, eo, st, 0, 0, finished, transitions,
                                                  [&](State&& n, std::uint32_t) {
                                                      std::vector<std::uint32_t> key;
                                                      reduced.pack(n, key);
                                                      out.insert(std::move(key));
                                                  });
        return std::tuple(std::move(out), found ? int(found->property) : -1, finished);
    };
    bool merged = false;
    for (const auto& [key, states] : groups) {
        const auto first = next(states[0]);
        for (std::size_t i = 1; i < states.size(); ++i) {
            merged = true;
            RC_ASSERT(next(states[i]) == first);
        }
    }
    RC_TAG(merged ? "merged" : "nothing merged");
}

} // namespace
