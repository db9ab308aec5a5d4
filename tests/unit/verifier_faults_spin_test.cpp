// Issue 32, SPIN's side: its assertions fire on a Promela scheduler with the same
// faults the explorer's checks are held to (tests/unit/verifier_faults_test.cpp),
// and when the engines' state counts differ by construction, verify says that
// they disagree, never that they agree.
#include "cli/verify_text.hpp"
#include "test_util.hpp"

#include <hrcplan/verify/spin.hpp>
#include <hrcplan/verify/verify_job.hpp>

#include <gtest/gtest.h>

#include <sstream>

using namespace hrcplan;
using namespace hrcplan::testing;
using verify::Property;

namespace {

/// Replaces the one occurrence of `from` in the model (the test fails when the
/// scheduler's text moved on and the fault no longer applies).
std::function<void(std::string&)> replace(std::string from, std::string to) {
    return [from = std::move(from), to = std::move(to)](std::string& model) {
        auto at = model.find(from);
        ASSERT_NE(at, std::string::npos) << "the fault's text is not in the model: " << from;
        ASSERT_EQ(model.find(from, at + 1), std::string::npos) << "twice in the model: " << from;
        model.replace(at, from.size(), to);
    };
}

verify::SpinResult spin_with(const Job& job, std::function<void(std::string&)> fault) {
    verify::SpinOptions o;
    o.liveness = false;
    o.rewrite_model = std::move(fault);
    return verify::spin_verify(job, {full_scenario(job)}, o);
}

const char* level_job = "job \"i5\"\nactor H human levels 1..2\nactor R robot\n"
                        "task P \"p\" by R duration 5\ntask N \"novice\" by H duration 3\n"
                        "task E \"expert\" by H level 2\n"
                        "task F \"final\" by H after (N | E) & P final\n";

TEST(VerifierFaultsSpin, TheLevelRuleAssertionFiresOnASchedulerWithoutTheRule) {
    if (auto missing = verify::spin_missing())
        GTEST_SKIP() << *missing;
    Job job = parse_ok(level_job);
    auto clean = spin_with(job, {});
    ASSERT_TRUE(clean.complete) << clean.note;
    EXPECT_TRUE(clean.holds);
    auto faulty = spin_with(
        job, replace("ok && a_human[qa] && !waive -> level_rule(qy, qa); team_rule(qy, qa)",
                     "ok && a_human[qa] && !waive -> skip"));
    EXPECT_FALSE(faulty.holds) << faulty.note;
    ASSERT_TRUE(faulty.counterexample);
    EXPECT_EQ(faulty.counterexample->property, Property::level_rule);
}

TEST(VerifierFaultsSpin, TheNeededAssertionFiresOnASchedulerThatStartsDiscardedTasks) {
    if (auto missing = verify::spin_missing())
        GTEST_SKIP() << *missing;
    Job job = parse_ok("job \"i1\"\nactor H human\nactor R robot\n"
                       "task A \"a\" by R duration 2\ntask B \"b\" by H\n"
                       "task F \"final\" by H after A | B final\n");
    auto clean = spin_with(job, {});
    ASSERT_TRUE(clean.complete) << clean.note;
    EXPECT_TRUE(clean.holds);
    auto faulty = spin_with(
        job, replace(":: pick == NONE && on_[qy] && st[qy] == PENDING && need[qy] && vd[froot[qy]]",
                     ":: pick == NONE && on_[qy] && st[qy] == PENDING && vd[froot[qy]]"));
    EXPECT_FALSE(faulty.holds) << faulty.note;
    ASSERT_TRUE(faulty.counterexample);
    EXPECT_EQ(faulty.counterexample->property, Property::needed);
    // the trail was read up to its error: a replay past it loops inside a d_step
    EXPECT_FALSE(faulty.counterexample->scenario.present.empty());
}

// A second process that flips a bit once: every state of the model comes twice,
// nothing breaks, and SPIN's count is no longer the explorer's + 2.
TEST(VerifierFaultsSpin, CountsThatDifferAreReportedAsADisagreementNeverAsAgreement) {
    if (auto missing = verify::spin_missing())
        GTEST_SKIP() << *missing;
    Job job = parse_ok(level_job);
    verify::VerifyOptions o;
    o.symmetry = false;
    o.dead_tasks = false; // the explorer's own count, which SPIN's is compared with
    o.failure_sets = false;
    o.threads = 1;
    auto agree = verify::verify_job(job, o);
    ASSERT_TRUE(agree.engines_compared);
    ASSERT_TRUE(agree.states_compared);
    EXPECT_TRUE(agree.states_agree);
    EXPECT_TRUE(agree.engines_agree);
    EXPECT_TRUE(agree.ok);
    o.spin_model_fault = [](std::string& model) {
        model += "\nbit hrcplan_fault_flip;\nactive proctype hrcplan_fault() { hrcplan_fault_flip "
                 "= 1 }\n";
    };
    auto r = verify::verify_job(job, o);
    ASSERT_TRUE(r.spin);
    EXPECT_TRUE(r.spin->holds) << r.spin->note;
    ASSERT_TRUE(r.states_compared);
    EXPECT_NE(r.spin->states, r.explored + 2);
    EXPECT_FALSE(r.states_agree);
    EXPECT_FALSE(r.engines_agree);
    EXPECT_FALSE(r.ok);
    const std::string words = cli::verdict_words(r, o);
    EXPECT_EQ(words.find("agree)"), std::string::npos) << words;
    EXPECT_NE(words.find("disagree"), std::string::npos) << words;
    std::ostringstream text;
    cli::report_text(text, job, r, o, words);
    EXPECT_NE(text.str().find("(NOT the explorer's " + std::to_string(r.explored) + " + 2)"),
              std::string::npos)
        << text.str();
    EXPECT_NE(text.str().find("THE ENGINES DISAGREE"), std::string::npos);
    EXPECT_EQ(text.str().find("explore and SPIN agree"), std::string::npos);
}

// Issue 24's level rule in SPIN's model too: on the job where Ann does N at once
// (E is Bob's), SPIN's scheduler makes the core's runs, state for state (with
// Bob's E counted for Ann, mutant pml-level-rule-counts-others, it holds her back
// and the counts part).
TEST(VerifierFaultsSpin, SpinsLevelRuleWeighsOnlyWhatTheOperatorCanTake) {
    if (auto missing = verify::spin_missing())
        GTEST_SKIP() << *missing;
    Job job = parse_ok("job \"team\"\nactor Ann human levels 1..2\nactor Bob human levels 1..2\n"
                       "task L \"l\" by Bob duration 10\ntask N \"n\" by Ann duration 2\n"
                       "task E \"e\" by Bob level 2 duration 2\n"
                       "task F \"f\" by any human after (N | E) & L final\n");
    verify::VerifyOptions o;
    o.symmetry = false;
    o.dead_tasks = false;
    o.failure_sets = false;
    o.threads = 1;
    auto r = verify::verify_job(job, o);
    ASSERT_TRUE(r.spin);
    EXPECT_TRUE(r.spin->holds) << r.spin->note;
    ASSERT_TRUE(r.states_compared);
    EXPECT_EQ(r.spin->states, r.explored + 2);
    EXPECT_TRUE(r.engines_agree);
    EXPECT_TRUE(r.ok);
}

// Verdicts that differ are a disagreement too (mutant agreement-ignores-verdicts
// looked only at the counts): SPIN's model without the level rule fails I5 where
// the explorer, on the core, finds the job holds.
TEST(VerifierFaultsSpin, VerdictsThatDifferAreADisagreement) {
    if (auto missing = verify::spin_missing())
        GTEST_SKIP() << *missing;
    Job job = parse_ok(level_job);
    verify::VerifyOptions o;
    o.failure_sets = false;
    o.threads = 1;
    o.spin_model_fault =
        replace("ok && a_human[qa] && !waive -> level_rule(qy, qa); team_rule(qy, qa)",
                "ok && a_human[qa] && !waive -> skip");
    auto r = verify::verify_job(job, o);
    ASSERT_TRUE(r.spin);
    EXPECT_FALSE(r.spin->holds);
    ASSERT_TRUE(r.engines_compared);
    EXPECT_FALSE(r.engines_agree);
    EXPECT_FALSE(r.ok);
    const std::string words = cli::verdict_words(r, o);
    EXPECT_EQ(words.find("agree)"), std::string::npos) << words;
    std::ostringstream text;
    cli::report_text(text, job, r, o, words);
    EXPECT_NE(text.str().find("THE ENGINES DISAGREE"), std::string::npos) << text.str();
}

} // namespace
