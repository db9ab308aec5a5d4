#include "test_util.hpp"

#include <hrcplan/builder.hpp>
#include <hrcplan/detail/job_data.hpp>
#include <hrcplan/print.hpp>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

TEST(Job, CopiesShareTheirData) {
    Job a = parse_ok(slurp(source_path("models/casing-assembly.job")));
    Job b = a;
    EXPECT_EQ(&detail::data_of(a), &detail::data_of(b));
    EXPECT_EQ(a, b);
}

TEST(Job, IdsAreDenseInDefinitionOrderAndFoundByName) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    ASSERT_EQ(job.top_level_count(), 15u);
    for (TaskId t = 0; t < 15; ++t) {
        EXPECT_EQ(job.id(t), "T" + std::to_string(t + 1));
        EXPECT_EQ(job.find(job.id(t)), t);
    }
    EXPECT_FALSE(job.find("T16"));
    EXPECT_EQ(job.find_actor("R"), 1u);
    EXPECT_FALSE(job.find_actor("X"));
}

TEST(Job, TopologicalOrderPutsDependenciesFirst) {
    Job job = parse_ok(slurp(source_path("models/gearbox-assembly.job")));
    std::vector<std::size_t> rank(job.top_level_count());
    auto order = job.topological_order();
    ASSERT_EQ(order.size(), job.top_level_count());
    for (std::size_t i = 0; i < order.size(); ++i)
        rank[order[i]] = i;
    for (TaskId t = 0; t < job.top_level_count(); ++t)
        for_each_ref(job.precedence(t), [&](TaskId u) { EXPECT_LT(rank[u], rank[t]); });
}

TEST(Job, DependentsListEachDependentOnce) {
    Job job = parse_ok(
        "job \"x\"\nactor H human\ntask A \"a\" by H\ntask B \"b\" by H after A & (A | A)\n"
        "task C \"c\" by H after A final\n");
    auto deps = job.dependents(0);
    ASSERT_EQ(deps.size(), 2u);
    EXPECT_EQ(deps[0], 1u);
    EXPECT_EQ(deps[1], 2u);
    EXPECT_TRUE(job.dependents(2).empty());
}

TEST(Job, AtMost200BytesPerTask) {
    std::string text = "job \"stations\"\nactor H human levels 1..2\nactor R robot optional\n"
                       "task S0 \"Start the job\" by H\n";
    for (int k = 1; k <= 2500; ++k) {
        std::string p = "S" + std::to_string(k - 1), n = std::to_string(k);
        text += "task R" + n + " \"Station " + n + ", robot\" by R after " + p +
                " duration 2 uses cell" + n + "\n";
        text +=
            "task N" + n + " \"Station " + n + ", step by step\" by H after " + p + " duration 4\n";
        text += "task E" + n + " \"Station " + n + ", expert\" by H after " + p +
                " level 2 duration 3\n";
        text += "task S" + n + " \"Check station " + n + "\" by any human after R" + n + " | N" +
                n + " | E" + n + (k == 2500 ? " final" : "") + "\n";
    }
    Job job = parse_ok(text);
    ASSERT_EQ(job.top_level_count(), 10001u);
    EXPECT_LT(job.memory_bytes() / job.top_level_count(), 200u);
}

TEST(Job, FormulasAreCompact) {
    Job job = parse_ok("job \"x\"\nactor H human\ntask A \"a\" by H\ntask B \"b\" by H\n"
                       "task C \"c\" by H after (A & B) | B final\n");
    EXPECT_EQ(sizeof(FormulaNode), 4u);
    // `true` is one shared node; C's formula is any(all(A, B), B): 5 nodes
    EXPECT_EQ(detail::data_of(job).formulas.size(), 1u + 5u);
    EXPECT_EQ(job.precedence(2).size(), 5u);
}

TEST(Job, BuilderAppliesTheParsersValidation) {
    auto built = JobBuilder("b")
                     .human("H", 1, 2)
                     .task(TaskDef("A", "a", "H").level(3))
                     .task(TaskDef("B", "b", "X").after("A & Q").final())
                     .build();
    EXPECT_FALSE(built.job);
    EXPECT_EQ(codes(built.diagnostics),
              (std::vector<std::string>{"level-range", "undeclared-actor", "unknown-task"}));
}

TEST(Job, BuilderReportsBadFormulaText) {
    auto built =
        JobBuilder("b").human("H").task(TaskDef("A", "a", "H").after("(B &").final()).build();
    EXPECT_FALSE(built.job);
    ASSERT_TRUE(built.diagnostics.has_errors());
    EXPECT_NE(built.diagnostics.items()[0].message.find("precedence of A"), std::string::npos);
}

TEST(Job, BuilderAndParserMakeEqualJobs) {
    auto built = JobBuilder("figure-1")
                     .human("H")
                     .robot("R")
                     .task(TaskDef("T1", "Pick part A", "R"))
                     .task(TaskDef("T2", "Pick part B", "H"))
                     .task(TaskDef("T3", "Place part A", "R").after(FormulaSpec::ref("T1")))
                     .task(TaskDef("T4", "Hold part A", "H").after("T1"))
                     .task(TaskDef("T5", "Place part B", "H").after("T2"))
                     .task(TaskDef("T6", "Final", "H")
                               .after((FormulaSpec::ref("T3") & FormulaSpec::ref("T4")) |
                                      FormulaSpec::ref("T5"))
                               .final())
                     .build();
    ASSERT_TRUE(built.job) << render(built.diagnostics, "b");
    Job parsed = parse_ok(slurp(source_path("models/figure-1.job")));
    EXPECT_EQ(*built.job, parsed);
}

TEST(Job, BuilderRecoveryBlocks) {
    auto built = JobBuilder("r")
                     .human("H")
                     .robot("R", true)
                     .task(TaskDef("T4", "Place", "R")
                               .retries(1)
                               .restore({TaskDef("ask", "Ask", "H"),
                                         TaskDef("home", "Home", "R").after("ask")}))
                     .task(TaskDef("F", "Final", "any human").after("T4").final())
                     .build();
    ASSERT_TRUE(built.job) << render(built.diagnostics, "b");
    EXPECT_EQ(built.job->qualified_id(3), "T4.restore.home");
}

TEST(Job, EqualityIgnoresPositionsButNotContent) {
    Job a = parse_ok("job \"x\"\nactor H human\ntask A \"a\" by H final\n");
    Job b = parse_ok("job \"x\"\n\n\nactor   H human\n  task A \"a\" by H final\n");
    Job c = parse_ok("job \"x\"\nactor H human\ntask A \"a\" by H duration 2 final\n");
    EXPECT_EQ(a, b);
    EXPECT_NE(a, c);
}

} // namespace
