#include "test_util.hpp"

#include <hrcplan/print.hpp>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

TEST(Print, CanonicalForm) {
    Job job = parse_ok(
        "job   \"x\"\nactor R robot optional\nactor H human levels 1..1\n"
        "task B \"b\" by H\ntask A \"a\"   by R after B level 1 duration 1 retries 0 final\n");
    EXPECT_EQ(print(job), "job \"x\"\n\nactor R robot optional\nactor H human\n\n"
                          "task B \"b\" by H\ntask A \"a\" by R after B final\n");
}

TEST(Print, AttributesInCanonicalOrder) {
    Job job = parse_ok(
        "job \"x\"\nactor H human levels 1..2\ntask B \"b\" by H\n"
        "task A \"a\" by H final retries 2 uses w, v duration 0.25 level 2 after B | true {\n"
        "  correct { task f \"f\" by H }\n}\n");
    EXPECT_EQ(print(job),
              "job \"x\"\n\nactor H human levels 1..2\n\ntask B \"b\" by H\n"
              "task A \"a\" by H after B | true level 2 duration 0.25 uses w, v retries 2 final {\n"
              "  correct {\n    task f \"f\" by H\n  }\n}\n");
}

TEST(Print, BracketsOnlyWhereNeededOrForReading) {
    Job job = parse_ok(
        "job \"x\"\nactor H human\ntask A \"a\" by H\ntask B \"b\" by H\ntask C \"c\" by H\n"
        "task D \"d\" by H after A & (B | C) & ((A)) | (B & C) final\n");
    EXPECT_EQ(print_formula(job, job.precedence(3)), "(A & (B | C) & A) | (B & C)");
}

TEST(Print, QuotesEscapes) {
    EXPECT_EQ(quote("a\"b\\c"), "\"a\\\"b\\\\c\"");
}

TEST(Print, EveryModelIsCanonicalAndRoundTrips) {
    for (const char* name :
         {"figure-1", "casing-assembly", "casing-assembly-parallel", "gearbox-assembly"}) {
        std::string text = slurp(source_path(std::string("models/") + name + ".job"));
        Job job = parse_ok(text);
        EXPECT_EQ(print(job), text) << name;
        EXPECT_EQ(parse_ok(print(job)), job) << name;
    }
}

} // namespace
