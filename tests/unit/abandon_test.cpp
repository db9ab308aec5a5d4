// Abandoned work (issue 11): a running task of no more use is abandoned, its
// actor freed, and every part of hrcplan says so: the core's effects, simulate,
// replay and both checkers, run, and the pictures. Split from verdicts_test.cpp.
#include "regressions.hpp"
#include "run_support.hpp"
#include "test_util.hpp"

#include "cli/commands.hpp"
#include "cli/pictures.hpp"
#include "cli_run.hpp"

#include <hrcplan/scheduler.hpp>
#include <hrcplan/simulate.hpp>
#include <hrcplan/verify/checks.hpp>
#include <hrcplan/verify/pictures.hpp>
#include <hrcplan/verify/replay.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <map>
#include <regex>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

TEST(Abandon, ARunningTaskOfNoMoreUseIsAbandonedAndItsActorFreed) {
    Job job = regression("abandon");
    Simulation sim = simulate_ok(job, full_scenario(job));
    ASSERT_TRUE(sim.summary.finished);
    auto it = std::find_if(sim.events.begin(), sim.events.end(),
                           [](const TraceEvent& e) { return e.kind == "abandoned"; });
    ASSERT_NE(it, sim.events.end());
    EXPECT_EQ(it->task, "A");
    EXPECT_EQ(it->actor, "R");
    EXPECT_EQ(it->time, 1);
    EXPECT_NE(it->description.find("abandoned while it ran"), std::string::npos) << it->description;
    EXPECT_EQ(sim.summary.makespan, 3);
    EXPECT_EQ(sim.summary.wasted, 1); // the robot's first second on A
    EXPECT_EQ(sim.summary.actors[*job.find_actor("R")].wasted, 1);
    // the state: A pending again (discarded), R free
    EXPECT_EQ(sim.final_state.status(*find_node(sim.final_state, "A")), Status::pending);
}

TEST(Abandon, TheCoreNamesTheAbandonmentInTheTransitionThatCausedIt) {
    Job job = regression("abandon");
    State s = start(job, full_scenario(job)).value();
    s = schedule(s).state; // C on H, A on R
    Observed done = observe_effects(s, Succeeded{"C"}).value();
    EXPECT_TRUE(done.effects.abandoned.empty());
    s = done.state;
    auto sch = schedule(s); // X starts, deciding F's choice for X: A is of no more use
    ASSERT_EQ(sch.effects.abandoned.size(), 1u);
    EXPECT_EQ(node_name(sch.state, sch.effects.abandoned[0].task), "A");
    EXPECT_EQ(sch.effects.abandoned[0].actor, *job.find_actor("R"));
    EXPECT_EQ(sch.effects.abandoned[0].after_starts, 1u); // after X's start
    EXPECT_EQ(sch.state.busy_with(*job.find_actor("R")), no_node);
    // a late report of the abandoned task is an error, and the state stays
    auto late = observe(sch.state, Succeeded{"A"});
    ASSERT_FALSE(late.ok());
    EXPECT_NE(late.error().message.find("not running"), std::string::npos);
}

TEST(Abandon, ReplayAcceptsSimulatesOwnTraceWithTheAbandonment) {
    std::string trace = (std::filesystem::temp_directory_path() /
                         ("hrcplan-abandon-" + std::to_string(::getpid()) + ".trace"))
                            .string();
    auto sim = cli_run({"simulate", source_path("models/regressions/abandon.job"), "--json"});
    ASSERT_EQ(sim.code, 0) << sim.err;
    EXPECT_NE(sim.out.find("\"event\":\"abandoned\""), std::string::npos);
    std::ofstream(trace) << sim.out;
    auto r = cli_run({"replay", source_path("models/regressions/abandon.job"), trace});
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("valid"), std::string::npos) << r.out;
    // an abandoned attempt still holds its actor: a second task on R meanwhile breaks actor-busy
    std::ofstream(trace) << "0 1 R A abandoned\n0 1 H C\n0.5 1.5 R Y\n1 2 H X\n2 3 H F\n";
    auto bad = cli_run({"replay", source_path("models/regressions/abandon.job"), trace, "--all"});
    EXPECT_EQ(bad.code, 1);
    EXPECT_NE(bad.err.find("actor-busy"), std::string::npos) << bad.err; // a diagnostic: stderr
    std::filesystem::remove(trace);
}

TEST(Abandon, BothCheckersTreatAnAbandonedAttemptAlike) {
    Job job = regression("abandon");
    using verify::TraceEntry;
    ActorId H = *job.find_actor("H"), R = *job.find_actor("R");
    std::vector<TraceEntry> good{{*job.find("A"), R, 0, 1, 1, true},
                                 {*job.find("C"), H, 0, 1, 2, false},
                                 {*job.find("X"), H, 1, 2, 3, false},
                                 {*job.find("F"), H, 2, 3, 4, false}};
    EXPECT_TRUE(verify::check_trace(job, full_scenario(job), good).valid());
    EXPECT_TRUE(verify::z3_check_trace(job, full_scenario(job), good).valid());
    // abandoned past its duration: a duration error in both
    auto longer = good;
    longer[0].end = 11;
    auto direct = verify::check_trace(job, full_scenario(job), longer);
    auto z3 = verify::z3_check_trace(job, full_scenario(job), longer);
    ASSERT_FALSE(direct.valid());
    EXPECT_EQ(direct.first()->rule, verify::Rule::duration);
    ASSERT_EQ(z3.violations.size(), direct.violations.size());
    EXPECT_EQ(z3.first()->rule, verify::Rule::duration);
    // an abandoned task is not done: what needs it alone has not met its precedence
    std::vector<TraceEntry> only{{*job.find("A"), R, 0, 1, 1, true},
                                 {*job.find("X"), H, 1, 2, 2, false},
                                 {*job.find("F"), H, 2, 3, 3, false}};
    EXPECT_EQ(verify::check_trace(job, full_scenario(job), only).first()->rule,
              verify::Rule::precedence);
    EXPECT_EQ(verify::z3_check_trace(job, full_scenario(job), only).first()->rule,
              verify::Rule::precedence);
}

TEST(Abandon, RunTellsTheCellToStopTheAbandonedTask) {
    Child c({binary(), "run", source_path("models/regressions/abandon.job")});
    c.send("{\"event\":\"succeeded\",\"task\":\"C\"}");
    c.close_input();
    auto lines = c.lines();
    EXPECT_EQ(c.wait_exit(), 0);
    std::vector<std::string> seen;
    for (const auto& l : lines) {
        auto j = nlohmann::json::parse(l);
        seen.push_back(j["event"].get<std::string>() +
                       (j.contains("task") ? " " + j["task"].get<std::string>() : ""));
        if (j["event"] == "abandoned") {
            EXPECT_EQ(j["actor"], "R");
            EXPECT_NE(j["why"].get<std::string>().find("abandoned while it ran"),
                      std::string::npos);
        }
    }
    // X starts (deciding F's choice), then A is abandoned: R is free again
    auto x = std::find(seen.begin(), seen.end(), "start X");
    auto a = std::find(seen.begin(), seen.end(), "abandoned A");
    ASSERT_NE(x, seen.end()) << ::testing::PrintToString(seen);
    ASSERT_NE(a, seen.end()) << ::testing::PrintToString(seen);
    EXPECT_LT(x, a);
}

TEST(Abandon, AnActorLossThatReopensAChoiceAbandonsWhatOnlyTheLostWayNeeded) {
    Job job = regression("loss-abandons");
    SimulationScript script;
    script.losses.push_back({"R", 1.0});
    Simulation sim = simulate_ok(job, full_scenario(job), script);
    ASSERT_TRUE(sim.summary.finished) << sim.summary.blocked;
    auto it = std::find_if(sim.events.begin(), sim.events.end(),
                           [](const TraceEvent& e) { return e.kind == "abandoned"; });
    ASSERT_NE(it, sim.events.end());
    EXPECT_EQ(it->task, "P");
    EXPECT_EQ(it->actor, "H");
    EXPECT_EQ(it->time, 1);
    EXPECT_EQ(sim.summary.makespan, 4); // B at 1-3, F at 3-4: P's 5 units are not waited for
    EXPECT_EQ(sim.summary.actors[*job.find_actor("H")].wasted, 1);
}

TEST(Abandon, TheGanttChartAndTheTracePictureShowTheAbandonment) {
    Job job = regression("abandon");
    Simulation sim = simulate_ok(job, full_scenario(job));
    std::string svg = cli::gantt_svg(job, sim.events, sim.summary.makespan, "abandon");
    auto bar = svg.find("class=\"bar interrupted\" data-task=\"A\"");
    EXPECT_NE(bar, std::string::npos) << svg.substr(0, 2000);
    EXPECT_NE(svg.find("A abandoned"), std::string::npos);
    // simulate's output as a trace: A ends abandoned (its work lost), not running nor
    // merely discarded, and the picture gives it a colour and a legend entry of its own
    auto out = cli_run({"simulate", source_path("models/regressions/abandon.job"), "--json"});
    std::ostringstream err;
    auto marks = cli::marks_from_trace(job, "sim.json", out.out, err);
    ASSERT_TRUE(marks) << err.str();
    EXPECT_EQ(marks->at("A").outcome, verify::TaskMark::Outcome::abandoned);
    EXPECT_EQ(marks->at("X").outcome, verify::TaskMark::Outcome::done);
    verify::DotOptions d;
    d.marks = *marks;
    std::string dot = verify::export_dot(job, d);
    auto a = dot.find("  \"A\" [");
    ASSERT_NE(a, std::string::npos) << dot;
    EXPECT_NE(dot.substr(a, dot.find('\n', a) - a).find("fillcolor=\"#f5b041\""), std::string::npos)
        << dot;
    EXPECT_NE(dot.find("abandoned while running"), std::string::npos);
}

// ----------------------------------------------------------- 6. the team rule

} // namespace
