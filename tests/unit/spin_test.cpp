// SPIN on the bundled models: the good ones verify clean with SPIN agreeing with
// the explorer (verdict and states); every seeded bug is found by SPIN too, and
// its trail, replayed in the core, ends blocked: the property it broke in SPIN.
#include "test_util.hpp"

#include "cli/commands.hpp"
#include "cli_run.hpp"

#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/spin.hpp>
#include <hrcplan/verify/verify_job.hpp>

#include <filesystem>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

verify::ExploreOptions unreduced() {
    verify::ExploreOptions eo;
    eo.symmetry = false; // the abstraction's own count, which SPIN's matches
    eo.dead_tasks = false;
    return eo;
}

TEST(Spin, IsInstalled) {
    EXPECT_FALSE(verify::spin_missing().has_value()) << *verify::spin_missing();
}

// gearbox-assembly is verified by the ctest model.verify_gearbox (it takes minutes)
TEST(Spin, GoodModelsVerifyCleanAndBothEnginesAgree) {
    for (const auto& dir : {"models", "models/impossible", "models/regressions"})
        for (const auto& file : jobs_in(dir)) {
            if (file.find("gearbox") != std::string::npos)
                continue;
            Job job = parse_ok(slurp(file));
            std::size_t states = 0;
            for (const auto& s : scenario_space(job)) {
                verify::ExploreOptions eo;
                eo.symmetry = false; // the abstraction's own count, which SPIN's matches
                eo.dead_tasks = false;
                auto r = verify::explore(job, s, eo);
                EXPECT_FALSE(r.violation) << file;
                states += r.states;
            }
            verify::SpinOptions so;
            so.optimize = false; // small models: building pan.c costs more than searching
            auto spin = verify::spin_verify(job, {}, so);
            EXPECT_TRUE(spin.complete) << file << ": " << spin.note;
            EXPECT_TRUE(spin.holds)
                << file << (spin.counterexample ? ": " + spin.counterexample->message : "");
            // the same abstraction (docs/semantics.md#16-the-promela-export-in-brief)
            EXPECT_EQ(spin.states, states + 2) << file;
        }
}

TEST(Spin, EverySeededBugIsFoundAndItsTrailBreaksTheSamePropertyInTheCore) {
    for (const auto& file : jobs_in("models/broken-runtime")) {
        Job job = parse_ok(slurp(file));
        auto spin = verify::spin_verify(job, {});
        ASSERT_TRUE(spin.complete) << file << ": " << spin.note;
        EXPECT_FALSE(spin.holds) << file;
        ASSERT_TRUE(spin.counterexample) << file;
        const auto& c = *spin.counterexample;
        // the trail's events fit the core, and the run ends blocked (I7) or loses
        // the final task after a covered failure (I2), as SPIN said
        auto rep = verify::replay_events(job, c.scenario, c.events, 2);
        EXPECT_TRUE(rep.fits) << file;
        if (c.property == verify::Property::resilience ||
            c.property == verify::Property::progress) {
            EXPECT_FALSE(rep.finished) << file;
            EXPECT_TRUE(rep.blocked.has_value()) << file;
        } else {
            EXPECT_EQ(c.property, verify::Property::recovery) << file << ": " << c.message;
        }
        // and the explorer, in that scenario, breaks a property too
        EXPECT_TRUE(verify::explore(job, c.scenario).violation) << file;
    }
}

TEST(Spin, VerifyBothEnginesOnTheReadmeModel) {
    std::ostringstream out, err;
    int code =
        cli::run({"verify", source_path("models/casing-assembly.job"), "--no-reduction"}, out, err);
    EXPECT_EQ(code, 0) << out.str() << err.str();
    EXPECT_NE(
        out.str().find("spin, every scenario in one model: 658 states (the explorer's 656 + 2)"),
        std::string::npos)
        << out.str();
    EXPECT_NE(out.str().find("(explore and SPIN agree)"), std::string::npos);
    // with the reductions (the default) the verdicts are compared, not the counts
    std::ostringstream red, rerr;
    EXPECT_EQ(cli::run({"verify", source_path("models/casing-assembly.job")}, red, rerr), 0);
    EXPECT_NE(red.str().find("658 states (not compared: the explorer's reductions stored 496; "
                             "--no-reduction compares them)"),
              std::string::npos)
        << red.str();
    EXPECT_NE(red.str().find("(explore and SPIN agree)"), std::string::npos);
    std::ostringstream out2, err2;
    EXPECT_EQ(cli::run({"verify", source_path("models/broken-runtime/failure-then-loss.job"),
                        "--engine", "spin"},
                       out2, err2),
              1);
    EXPECT_NE(out2.str().find("spin counterexample"), std::string::npos) << out2.str();
    EXPECT_NE(out2.str().find("the trail replayed in the core:"), std::string::npos);
}

// a deadline kills spin, cc or pan where they are (its whole process group), and
// the result is incomplete: nothing was established, so not "violated" either
TEST(Spin, ATimeBoundStopsSpinIncomplete) {
    Job job = parse_ok(slurp(source_path("models/gearbox-assembly.job"))); // minutes in SPIN
    verify::SpinOptions so;
    so.deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
    auto spin = verify::spin_verify(job, {}, so);
    EXPECT_FALSE(spin.complete);
    EXPECT_TRUE(spin.holds);
    EXPECT_FALSE(spin.counterexample);
    EXPECT_NE(spin.note.find("time bound (--max-time)"), std::string::npos) << spin.note;
    verify::SpinOptions passed;
    passed.deadline = std::chrono::steady_clock::now();
    auto none = verify::spin_verify(job, {}, passed);
    EXPECT_FALSE(none.complete);
    EXPECT_NE(none.note.find("time bound"), std::string::npos) << none.note;
}

// SPIN took 420 s of a 498 s gearbox run beside an explorer that took 1.4 s. Beside
// the explorer it has a budget (docs/verification.md#spins-budget): stopped there,
// the explorer decides, and the report says which budget stopped it.
TEST(Spin, ABudgetStopsSpinBesideTheExplorerWhichDecides) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    verify::VerifyOptions o;
    o.failure_sets = false;
    o.spin_budget_seconds = 0.001;
    auto r = verify::verify_job(job, o);
    ASSERT_TRUE(r.spin);
    EXPECT_FALSE(r.spin->complete);
    EXPECT_FALSE(r.spin_decided);
    EXPECT_EQ(r.verdict, verify::Verdict::holds); // the explorer's complete search
    EXPECT_NE(r.spin->note.find("its budget (--spin-budget 0.001s)"), std::string::npos)
        << r.spin->note;
    // a factor of the explorer's time, with its floor
    o.spin_budget_seconds = 0;
    o.spin_budget_factor = 1;
    o.spin_budget_floor = 0.001;
    r = verify::verify_job(job, o);
    EXPECT_FALSE(r.spin_decided);
    EXPECT_NE(r.spin->note.find("1x the explorer's"), std::string::npos) << r.spin->note;
    // the default budget leaves the casing job's SPIN run whole: the engines compared
    r = verify::verify_job(job, verify::VerifyOptions{});
    EXPECT_TRUE(r.spin_decided);
    EXPECT_TRUE(r.engines_compared);
    // SPIN alone has no budget: it is the only engine
    o.explore = false;
    r = verify::verify_job(job, o);
    EXPECT_TRUE(r.spin->complete) << r.spin->note;
    // the flag's forms
    for (const char* good : {"50x", "2.5x", "90s", "10m", "none"}) {
        std::ostringstream out, err;
        EXPECT_EQ(cli::run({"verify", source_path("models/casing-assembly.job"), "--spin-budget",
                            good, "--no-progress", "--engine", "explore"},
                           out, err),
                  0)
            << good << ": " << err.str();
    }
    for (const char* bad : {"3y", "x", "-5x", "0s", "0x10", ""}) {
        std::ostringstream out, err;
        EXPECT_EQ(cli::run({"verify", source_path("models/casing-assembly.job"), "--spin-budget",
                            bad, "--no-progress", "--engine", "explore"},
                           out, err),
                  2)
            << bad;
    }
}

TEST(Spin, ExportsArePlainText) {
    std::ostringstream out, err;
    ASSERT_EQ(cli::run({"export", source_path("models/casing-assembly.job"), "--format", "dot"},
                       out, err),
              0);
    EXPECT_EQ(out.str().rfind("digraph \"casing-assembly\" {", 0), 0u);
    EXPECT_NE(out.str().find("shape=diamond"), std::string::npos); // choice points
    std::ostringstream p, perr;
    ASSERT_EQ(cli::run({"export", source_path("models/casing-assembly.job")}, p, perr), 0);
    EXPECT_NE(p.str().find("ltl resilience"), std::string::npos);
    EXPECT_NE(p.str().find("assert(need[pick])"), std::string::npos); // I1
    std::ostringstream q, qerr;
    ASSERT_EQ(cli::run({"export", source_path("models/casing-assembly.job"), "--format", "smt2"}, q,
                       qerr),
              0);
    EXPECT_NE(q.str().find("declare-fun"), std::string::npos);
}

// issue 11, 1: a job with no `|` has no choice point in the model (there was a
// dummy one, which made an `&` a choice and let SPIN fail B non-restorably)
TEST(Spin, AJobWithoutAChoiceHasNoChoicePointInTheModel) {
    std::ostringstream out, err;
    ASSERT_EQ(cli::run({"export", source_path("models/regressions/forward-and.job")}, out, err), 0);
    EXPECT_NE(out.str().find("#define NCH 0\n"), std::string::npos);
}

// issue 11, 9: SPIN runs from argument vectors, so a work directory may hold any character
TEST(Spin, AWorkDirectoryWithAQuoteInItsName) {
    auto dir = std::filesystem::temp_directory_path() /
               ("hrcplan it's \"quoted\" " + std::to_string(::getpid()));
    std::ostringstream out, err;
    int code = cli::run({"verify", source_path("models/regressions/forward-and.job"), "--engine",
                         "spin", "--work-dir", dir.string()},
                        out, err);
    EXPECT_EQ(code, 0) << out.str() << err.str();
    EXPECT_NE(out.str().find("7 states"), std::string::npos) << out.str();
    EXPECT_TRUE(std::filesystem::exists(dir / "model.pml"));
    std::filesystem::remove_all(dir);
}

// issue 15: a model past pan's default state vector (1024 bytes): sized from the model
TEST(Spin, ALongChainFitsPansStateVector) {
    Job job = parse_ok(chain_job(220, false));
    verify::SpinOptions so;
    so.optimize = false;
    so.liveness = false;
    auto spin = verify::spin_verify(job, {}, so);
    ASSERT_TRUE(spin.complete) << spin.note;
    EXPECT_TRUE(spin.holds);
    std::size_t states = 0;
    for (const auto& s : scenario_space(job))
        states += verify::explore(job, s, unreduced()).states;
    EXPECT_EQ(spin.states, states + 2);
}

} // namespace
