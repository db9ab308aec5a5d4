#include "test_util.hpp"

#include <hrcplan/print.hpp>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

const char* figure1 = R"(job "figure-1"
actor H human
actor R robot
task T1 "Pick part A" by R
task T2 "Pick part B" by H
task T3 "Place part A" by R after T1
task T4 "Hold part A" by H after T1
task T5 "Place part B" by H after T2
task T6 "Final" by H after (T3 & T4) | T5 final
)";

TEST(Parse, Figure1Structure) {
    Job job = parse_ok(figure1);
    EXPECT_EQ(job.name(), "figure-1");
    ASSERT_EQ(job.actor_count(), 2u);
    EXPECT_EQ(job.actor(0).kind, ActorKind::human);
    EXPECT_EQ(job.actor(1).kind, ActorKind::robot);
    ASSERT_EQ(job.top_level_count(), 6u);
    EXPECT_EQ(job.id(job.final_task()), "T6");
    FormulaView f = job.precedence(*job.find("T6"));
    ASSERT_EQ(f.kind(), FormulaView::Kind::any);
    std::vector<FormulaView> ops(f.begin(), f.end());
    ASSERT_EQ(ops.size(), 2u);
    EXPECT_EQ(ops[0].kind(), FormulaView::Kind::all);
    EXPECT_TRUE(ops[1].is_ref());
    EXPECT_EQ(job.id(ops[1].task()), "T5");
    EXPECT_EQ(print_formula(job, f), "(T3 & T4) | T5");
    EXPECT_EQ(job.who_text(*job.find("T1")), "R");
    EXPECT_EQ(job.precedence(*job.find("T1")).kind(), FormulaView::Kind::truth);
}

TEST(Parse, PositionsAreLineAndColumnOfTheToken) {
    auto r = parse_job("job \"x\"\nactor H human\n  task  T1 \"a\" by H final\n");
    ASSERT_TRUE(r.job);
    SourcePos p = r.job->pos(0);
    EXPECT_EQ(p.line, 3u);
    EXPECT_EQ(p.column, 9u);
}

TEST(Parse, ColumnsCountCodePointsNotBytes) {
    auto r = parse_job(
        "job \"x\"\nactor H human\ntask T0 \"a\" by H\ntask T1 \"é\" by H after T0 ∨ T2 final\n");
    ASSERT_FALSE(r.job);
    // T2 is unknown; `é` is two bytes and `∨` three, columns count them once.
    ASSERT_EQ(r.diagnostics.size(), 1u) << render(r.diagnostics, "t", "");
    const auto& unknown = r.diagnostics.items()[0];
    EXPECT_EQ(unknown.code, "unknown-task");
    EXPECT_EQ(unknown.pos.line, 4u);
    EXPECT_EQ(unknown.pos.column, 29u);
}

TEST(Parse, PaperConnectivesAndNestedSameOperatorsFlatten) {
    Job a = parse_ok(
        "job \"x\"\nactor H human\ntask A \"a\" by H\ntask B \"b\" by H\ntask C \"c\" by H\n"
        "task D \"d\" by H after (A ∧ (B ∧ C)) ∨ (A | B) final\n");
    Job b = parse_ok(
        "job \"x\"\nactor H human\ntask A \"a\" by H\ntask B \"b\" by H\ntask C \"c\" by H\n"
        "task D \"d\" by H after A & B & C | A | B final\n");
    EXPECT_EQ(a, b);
    EXPECT_EQ(print_formula(a, a.precedence(3)), "(A & B & C) | A | B");
}

TEST(Parse, AttributesInAnyOrderAndDefaults) {
    Job job = parse_ok("job \"x\"\nactor H human levels 1..3 optional\nactor R robot\n"
                       "task A \"a\" by R\n"
                       "task B \"b\" by any human final uses fixture, press retries 2 level 2 "
                       "duration 2.5 after A\n");
    TaskId b = *job.find("B");
    EXPECT_EQ(job.level(b), 2);
    EXPECT_DOUBLE_EQ(job.duration(b), 2.5);
    EXPECT_EQ(job.retries(b), 2);
    ASSERT_EQ(job.resources(b).size(), 2u);
    EXPECT_EQ(job.resource_name(job.resources(b)[1]), "press");
    EXPECT_EQ(job.who(b).kind, Who::Kind::any_human);
    TaskId a = *job.find("A");
    EXPECT_EQ(job.level(a), 1);
    EXPECT_DOUBLE_EQ(job.duration(a), 1.0);
    EXPECT_TRUE(job.actor(0).optional);
    EXPECT_EQ(job.actor(0).max_level, 3);
    EXPECT_EQ(job.actor(1).min_level, 1);
}

TEST(Parse, OptionalMayComeBeforeLevels) {
    Job job = parse_ok("job \"x\"\nactor H human optional levels 2..3\ntask A \"a\" by H final\n");
    EXPECT_TRUE(job.actor(0).optional);
    EXPECT_EQ(job.actor(0).min_level, 2);
}

TEST(Parse, StringsEscapes) {
    Job job = parse_ok(R"(job "say \"hi\" \\ bye"
actor H human
task A "tab	in" by H final
)");
    EXPECT_EQ(job.name(), "say \"hi\" \\ bye");
    EXPECT_EQ(job.description(0), "tab\tin");
}

TEST(Parse, RecoveryBlocksHaveLocalIdsAndDeterministicTemplateIds) {
    Job job = parse_ok(R"(job "r"
actor H human
actor R robot
task T4 "Place" by R retries 1 {
  restore {
    task ask "Ask" by H
    task home "Home" by R after ask
  }
  correct {
    task ask "Ask" by H
    task fix "Fix" by H after ask
  }
}
task F "Final" by H after T4 final
)");
    EXPECT_EQ(job.top_level_count(), 2u);
    EXPECT_EQ(job.task_count(), 6u);
    TaskId t4 = *job.find("T4");
    BlockId restore = job.restore_block(t4);
    BlockId correct = job.correct_block(t4);
    ASSERT_NE(restore, no_block);
    ASSERT_NE(correct, no_block);
    const Block& rb = job.block(restore);
    EXPECT_EQ(rb.owner, t4);
    EXPECT_EQ(rb.count, 2u);
    EXPECT_EQ(job.qualified_id(rb.first + 1), "T4.restore.home");
    EXPECT_EQ(job.id(job.precedence(rb.first + 1).task()), "ask");
    EXPECT_EQ(job.precedence(rb.first + 1).task(), rb.first); // the block's own `ask`
    const Block& cb = job.block(correct);
    EXPECT_EQ(job.precedence(cb.first + 1).task(), cb.first);
    EXPECT_EQ(job.block_of(cb.first), correct);
    EXPECT_FALSE(job.find("ask")); // not a top-level id
}

TEST(Parse, KeywordsAreReserved) {
    auto r = parse_job("job \"x\"\nactor H human\ntask final \"a\" by H final\n");
    ASSERT_FALSE(r.job);
    EXPECT_EQ(r.diagnostics.items()[0].message, "expected identifier, found 'final'");
}

TEST(Parse, EverySyntaxErrorIsReportedRecoveringAtTheNextDeclaration) {
    const char* text = "job \"x\"\n"
                       "actor H human\n"
                       "task A \"a\" H\n"             // missing by
                       "actor R robo\n"               // bad kind
                       "task B \"b\" by H after (A\n" // unclosed bracket
                       "task C \"c\" by H final\n";
    auto r = parse_job(text);
    ASSERT_FALSE(r.job);
    ASSERT_EQ(r.diagnostics.size(), 3u) << render(r.diagnostics, "t", text);
    EXPECT_EQ(r.diagnostics.items()[0].pos.line, 3u);
    EXPECT_EQ(r.diagnostics.items()[0].message, "expected 'by', found 'H'");
    EXPECT_EQ(r.diagnostics.items()[1].pos.line, 4u);
    EXPECT_EQ(r.diagnostics.items()[1].message, "expected 'human' or 'robot', found 'robo'");
    EXPECT_EQ(r.diagnostics.items()[2].pos.line, 6u);
    EXPECT_EQ(r.diagnostics.items()[2].message, "expected ')', found 'task'");
}

TEST(Parse, ErrorInsideABlockResumesAfterTheDeclaration) {
    const char* text =
        "job \"x\"\nactor H human\n"
        "task A \"a\" by H {\n  restore {\n    task r1 \"r\" H\n    task r2 \"r\" by H\n  }\n}\n"
        "task B \"b\" by H after A final level\n";
    auto r = parse_job(text);
    ASSERT_EQ(r.diagnostics.size(), 2u) << render(r.diagnostics, "t", text);
    EXPECT_EQ(r.diagnostics.items()[0].pos.line, 5u);
    EXPECT_EQ(r.diagnostics.items()[1].pos.line, 10u);
    EXPECT_EQ(r.diagnostics.items()[1].message, "expected integer, found end of file");
}

TEST(Parse, SemanticErrorsAllReportedWithPositions) {
    const char* text = "job \"x\"\nactor H human levels 1..2\n"
                       "task A \"a\" by X\n"
                       "task B \"b\" by H after Q level 5 final\n"
                       "task A \"c\" by H\n";
    auto r = parse_job(text);
    ASSERT_FALSE(r.job);
    EXPECT_EQ(codes(r.diagnostics), (std::vector<std::string>{"duplicate-id", "undeclared-actor",
                                                              "level-range", "unknown-task"}));
    for (const auto& d : r.diagnostics.items())
        EXPECT_TRUE(d.pos.known()) << d.message;
}

TEST(Parse, TooManySyntaxErrorsStop) {
    std::string text = "job \"x\"\n";
    for (int i = 0; i < 100; ++i)
        text += "task T" + std::to_string(i) + " \"t\" H\n";
    auto r = parse_job(text);
    EXPECT_EQ(r.diagnostics.error_count(), max_syntax_errors);
    EXPECT_EQ(r.diagnostics.items().back().code, "too-many-errors");
}

TEST(Parse, FormulaAlone) {
    Diagnostics d;
    auto f = parse_formula("(T3 & T4) | T5", d);
    ASSERT_TRUE(f);
    EXPECT_EQ(print_formula(*f), "(T3 & T4) | T5");
    EXPECT_FALSE(parse_formula("T3 &", d));
    EXPECT_TRUE(d.has_errors());
}

TEST(Parse, CommentsAreKeptForTheirDeclarations) {
    const char* text = "# header\njob \"x\"  # the job\n\n# the operator\nactor H human  # one\n\n"
                       "# first\ntask A \"a\" by H final  # done\n\n# end\n";
    Job job = parse_ok(text);
    EXPECT_EQ(print(job), text);
}

} // namespace
