// hrcplan/codec.hpp: a packed state unpacks to a state equal to it, and every
// transition that follows gives the same on both (docs/verification.md#the-packed-frontier),
// on generated jobs with recovery copies, corrections, decided and re-opened
// choices, losses, joins and level changes.
#include "invariant_harness.hpp"

#include <hrcplan/codec.hpp>
#include <hrcplan/parse.hpp>
#include <hrcplan/run.hpp>
#include <hrcplan/scheduler.hpp>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <fstream>
#include <sstream>

using namespace hrcplan;
using namespace hrcplan::testing;
using namespace hrcplan::testing::invariants;

namespace {

// every event a state could be given: each running task succeeding or failing
// either way, each actor lost or joining, each human one level up or down
std::vector<Event> candidate_events(const State& s) {
    const Job& job = s.job();
    std::vector<Event> out;
    for (NodeId x = 0; x < s.node_count(); ++x)
        if (s.status(x) == Status::running) {
            std::string name(node_name(s, x));
            out.push_back(Succeeded{name});
            out.push_back(Failed{name, FailureKind::restorable});
            out.push_back(Failed{name, FailureKind::non_restorable});
        }
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        out.push_back(ActorLost{job.actor(a).name});
        out.push_back(ActorJoined{job.actor(a).name});
        if (job.actor(a).kind == ActorKind::human) {
            out.push_back(LevelChanged{job.actor(a).name, job.actor(a).min_level});
            out.push_back(LevelChanged{job.actor(a).name, job.actor(a).max_level});
        }
    }
    return out;
}

// s and its unpacked copy: equal, packed alike, and alike under every event
void check_round_trip(StateCodec& codec, const State& s) {
    std::vector<std::uint8_t> bytes;
    codec.pack(s, bytes);
    State back = codec.unpack(bytes.data());
    RC_ASSERT(back == s);
    std::vector<std::uint8_t> again;
    codec.pack(back, again);
    RC_ASSERT(again == bytes);
    // what follows: the starts, and each event with its starts
    Step a = schedule_move(s), b = schedule_move(back);
    RC_ASSERT(a.state == b.state);
    RC_ASSERT(a.effects == b.effects);
    for (const Event& e : candidate_events(s)) {
        auto x = step(s, e);
        auto y = step(back, e);
        RC_ASSERT(x.ok() == y.ok());
        if (!x.ok()) {
            RC_ASSERT(x.error().message == y.error().message);
            continue;
        }
        RC_ASSERT(x.value().state == y.value().state);
        RC_ASSERT(x.value().effects == y.value().effects);
        // a successor round-trips too (its graph or scenario may be a new entry:
        // the tables number shared values by address, so the bytes may differ)
        std::vector<std::uint8_t> px;
        codec.pack(y.value().state, px);
        RC_ASSERT(codec.unpack(px.data()) == x.value().state);
    }
}

} // namespace

RC_GTEST_PROP(Codec, AnUnpackedStateIsTheStateForEveryTransitionThatFollows, ()) {
    GeneratedJob g = small_job();
    Scenario sc = gen_scenario(g.job);
    const std::vector<Event> events = events_of(drive(g.job, sc, Checks{}));
    auto run = replay(g.job, sc, events, StartOptions{6});
    RC_ASSERT(run.ok());
    StateCodec codec;
    check_round_trip(codec, run.value().initial);
    bool recovered = false;
    for (const Step& st : run.value().steps) {
        check_round_trip(codec, st.state);
        recovered = recovered || st.state.node_count() > g.job.top_level_count();
    }
    RC_TAG(recovered ? "with recovery copies" : "no copies");
}

// The tables: states that share a graph share its number; clear() forgets them.
TEST(Codec, StatesThatShareAGraphShareItsEntryAndClearForgetsThem) {
    std::ifstream in(std::string(HRCPLAN_SOURCE_DIR) + "/models/casing-assembly.job");
    std::stringstream text;
    text << in.rdbuf();
    auto parsed = parse_job(text.str());
    ASSERT_TRUE(parsed.job);
    const Job& job = *parsed.job;
    State s = start(job, full_scenario(job)).value();
    StateCodec codec;
    std::vector<std::uint8_t> bytes;
    const std::size_t first = codec.pack(s, bytes);
    State next = schedule_move(s).state;
    codec.pack(next, bytes);
    EXPECT_EQ(codec.graphs(), 1u);
    EXPECT_EQ(codec.scenarios(), 1u);
    EXPECT_EQ(codec.unpack(bytes.data()), s);
    EXPECT_EQ(codec.unpack(bytes.data() + first), next);
    // a failure inserts recovery copies: a graph of its own
    std::string running;
    for (NodeId x = 0; x < next.node_count(); ++x)
        if (next.status(x) == Status::running)
            running = node_name(next, x);
    ASSERT_FALSE(running.empty());
    auto failed = step(next, Failed{running, FailureKind::restorable});
    ASSERT_TRUE(failed.ok());
    // the casing job: every state of it in well under 100 bytes
    EXPECT_LT(first, 100u);
    codec.clear();
    EXPECT_EQ(codec.graphs(), 0u);
    bytes.clear();
    codec.pack(failed.value().state, bytes);
    EXPECT_EQ(codec.unpack(bytes.data()), failed.value().state);
}

// PersistentVector::for_each_difference (simulate's choices, O(what changed)):
// exactly the indices where the two vectors differ, in increasing order, whether
// one was made from the other by set()s or they were built apart.
RC_GTEST_PROP(Persistent, ForEachDifferenceNamesExactlyTheIndicesThatDiffer, ()) {
    const auto n = *rc::gen::inRange<std::size_t>(0, 3000);
    std::vector<int> base(n);
    for (auto& v : base)
        v = *rc::gen::inRange(0, 4);
    PersistentVector<int> a(base), b = a;
    std::vector<int> changed = base;
    const auto edits = *rc::gen::inRange(0, 40);
    for (int k = 0; k < edits && n > 0; ++k) {
        const auto i = *rc::gen::inRange<std::size_t>(0, n);
        const int v = *rc::gen::inRange(0, 4);
        b = b.set(i, v);
        changed[i] = v;
    }
    std::vector<std::size_t> expected;
    for (std::size_t i = 0; i < n; ++i)
        if (base[i] != changed[i])
            expected.push_back(i);
    std::vector<std::size_t> got;
    b.for_each_difference(a, [&](std::size_t i) { got.push_back(i); });
    RC_ASSERT(got == expected);
    // built apart: no sharing, the same answer
    got.clear();
    PersistentVector<int>(changed).for_each_difference(a, [&](std::size_t i) { got.push_back(i); });
    RC_ASSERT(got == expected);
    // of different sizes: every index past the shorter too
    std::vector<int> longer = changed;
    longer.push_back(7);
    got.clear();
    PersistentVector<int>(longer).for_each_difference(a, [&](std::size_t i) { got.push_back(i); });
    expected.push_back(n);
    RC_ASSERT(got == expected);
}
