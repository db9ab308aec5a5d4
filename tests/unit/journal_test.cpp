// The journal's format and reader (hrcplan/runtime/journal.hpp) and its checksums
// (hrcplan/runtime/digest.hpp), as pure functions of bytes.
#include "test_util.hpp"

#include <hrcplan/runtime/digest.hpp>
#include <hrcplan/runtime/journal.hpp>
#include <hrcplan/runtime/json.hpp>

#include <functional>
#include <set>

using namespace hrcplan;
using namespace hrcplan::testing;
using namespace hrcplan::runtime;

namespace {

TEST(Digest, Sha256GivesTheStandardVectors) {
    EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    EXPECT_EQ(sha256_hex("abc"),
              "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
              "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
              "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
    // every length around the block and padding boundaries differs
    std::set<std::string> seen;
    for (std::size_t n = 50; n < 140; ++n)
        EXPECT_TRUE(seen.insert(sha256_hex(std::string(n, 'x'))).second) << n;
}

TEST(Digest, Crc32cGivesTheStandardVectors) {
    EXPECT_EQ(crc32c("123456789"), 0xE3069283u);
    EXPECT_EQ(crc32c(""), 0u);
    EXPECT_EQ(crc32c(std::string(32, '\0')), 0x8A9136AAu);
    EXPECT_EQ(hex32(0xE3069283u), "e3069283");
}

Job casing() {
    return parse_ok(slurp(source_path("models/casing-assembly.job")));
}

std::string header_line(const nlohmann::json& header, std::uint32_t& crc) {
    return journal_line(header.dump(), 0, crc) + "\n";
}

std::string journal_with(const Job& job, const std::function<void(nlohmann::json&)>& edit) {
    auto h = journal_header(job, "abc", full_scenario(job), 16);
    edit(h);
    std::uint32_t crc = 0;
    return header_line(h, crc);
}

TEST(JournalFormat, HeaderValuesAreValidated) {
    Job job = casing();
    struct Case {
        std::function<void(nlohmann::json&)> edit;
        std::string message;
    };
    std::vector<Case> cases{
        {[](nlohmann::json& h) { h["max_failures"] = -5; },
         "\"max_failures\" must be an integer from 0"},
        {[](nlohmann::json& h) { h["max_failures"] = "x"; },
         "\"max_failures\" must be an integer from 0"},
        {[](nlohmann::json& h) { h["max_failures"] = 1.5; },
         "\"max_failures\" must be an integer from 0"},
        {[](nlohmann::json& h) { h["max_failures"] = 4294967296LL; },
         "\"max_failures\" must be an integer from 0"},
        {[](nlohmann::json& h) { h["scenario"]["levels"]["H"] = 4294967297LL; },
         "the level of H is 4294967297"},
        {[](nlohmann::json& h) { h["scenario"]["levels"]["H"] = 0; }, "outside its levels 1..2"},
        {[](nlohmann::json& h) { h["scenario"]["levels"]["H"] = "2"; },
         "the level of H must be an integer"},
        {[](nlohmann::json& h) { h["scenario"]["levels"].erase("R"); }, "every actor's level"},
        {[](nlohmann::json& h) { h["scenario"]["present"] = {"R"}; },
         "leaves out H, which is not optional"},
        {[](nlohmann::json& h) {
             h["scenario"]["present"] = {"H", "H", "R"};
         },
         "names \"H\" twice"},
        {[](nlohmann::json& h) {
             h["scenario"]["present"] = {"H", "X"};
         },
         "names \"X\", which the job does not have"},
        {[](nlohmann::json& h) { h["journal"] = 2; },
         "journal format 2, but this hrcplan reads format 1"},
        {[](nlohmann::json& h) { h.erase("journal"); }, "no format version"},
        {[](nlohmann::json& h) { h["journal"] = 1.0; }, "journal format 1.0, but"},
        {[](nlohmann::json& h) { h["extra"] = 1; }, "unknown field \"extra\""},
        {[](nlohmann::json& h) { h["job"] = "other"; }, "not a journal of job casing-assembly"},
        {[](nlohmann::json& h) { h["job_sha256"] = "def"; }, "another text of job casing-assembly"},
    };
    for (const auto& c : cases) {
        auto r = read_journal(job, "abc", journal_with(job, c.edit));
        EXPECT_EQ(r.error_line, 1u) << c.message;
        EXPECT_NE(r.error.find(c.message), std::string::npos) << r.error;
    }
    auto good = read_journal(job, "abc", journal_with(job, [](nlohmann::json&) {}));
    EXPECT_TRUE(good.error.empty()) << good.error;
    EXPECT_FALSE(good.fresh);
    EXPECT_EQ(good.max_failures, 16);
    EXPECT_EQ(good.scenario, full_scenario(job));
}

// header + events, each line chained to the one before
std::vector<std::string> lines_of(const Job& job, const std::vector<std::string>& events) {
    std::uint32_t crc = 0;
    std::vector<std::string> out{
        journal_line(journal_header(job, "abc", full_scenario(job), 16).dump(), 0, crc)};
    for (const auto& e : events) {
        std::uint32_t next = 0;
        out.push_back(journal_line(e, crc, next));
        crc = next;
    }
    return out;
}

std::string joined(const std::vector<std::string>& lines) {
    std::string s;
    for (const auto& l : lines)
        s += l + "\n";
    return s;
}

TEST(JournalFormat, ALostRepeatedOrMovedLineBreaksTheChain) {
    Job job = casing();
    auto lines = lines_of(job, {R"({"event":"succeeded","task":"T1"})",
                                R"({"event":"succeeded","task":"T2"})",
                                R"({"event":"succeeded","task":"T3"})"});
    auto good = read_journal(job, "abc", joined(lines));
    ASSERT_TRUE(good.error.empty()) << good.error;
    EXPECT_EQ(good.entries.size(), 3u);
    auto swapped = lines;
    std::swap(swapped[1], swapped[2]);
    EXPECT_EQ(read_journal(job, "abc", joined(swapped)).error_line, 2u);
    auto lost = lines;
    lost.erase(lost.begin() + 2);
    EXPECT_EQ(read_journal(job, "abc", joined(lost)).error_line, 3u);
    auto repeated = lines;
    repeated.insert(repeated.begin() + 2, lines[1]);
    EXPECT_EQ(read_journal(job, "abc", joined(repeated)).error_line, 3u);
}

TEST(JournalFormat, EveryBitOfEveryByteFlippedIsDetected) {
    Job job = casing();
    std::string all = joined(
        lines_of(job, {R"({"event":"succeeded","task":"T1","id":"e1"})",
                       R"({"event":"succeeded","task":"T2","id":2})",
                       R"({"event":"succeeded","task":"T3","id":18446744073709551615})",
                       R"({"event":"failed","task":"T4","kind":"non_restorable","id":-1})"}));
    ASSERT_TRUE(read_journal(job, "abc", all).error.empty());
    std::size_t detected = 0, tried = 0;
    for (std::size_t i = 0; i < all.size(); ++i)
        for (int bit = 0; bit < 8; ++bit) {
            std::string bad = all;
            bad[i] = static_cast<char>(bad[i] ^ (1 << bit));
            auto r = read_journal(job, "abc", bad);
            ++tried;
            if (!r.error.empty() && r.error_line >= 1)
                ++detected;
            else
                ADD_FAILURE() << "byte " << i << " bit " << bit << " not detected";
        }
    EXPECT_EQ(detected, tried);
}

TEST(JournalFormat, OnlyATornLastLineIsDroppedNotAStrayByteForItsNewline) {
    Job job = casing();
    auto lines = lines_of(
        job, {R"({"event":"succeeded","task":"T1"})", R"({"event":"succeeded","task":"T2"})"});
    std::string all = joined(lines);
    // every cut of the last line: dropped, and what is kept is the rest
    std::string before = joined({lines[0], lines[1]});
    for (std::size_t cut = before.size() + 1; cut < all.size(); ++cut) {
        auto r = read_journal(job, "abc", all.substr(0, cut));
        ASSERT_TRUE(r.error.empty()) << cut << ": " << r.error;
        EXPECT_EQ(r.keep, before.size());
        EXPECT_EQ(r.torn_line, 3u);
        EXPECT_EQ(r.entries.size(), 1u);
    }
    std::string stray = all;
    stray.back() = 'x';
    auto r = read_journal(job, "abc", stray);
    EXPECT_EQ(r.error_line, 3u);
    EXPECT_NE(r.error.find("stray byte"), std::string::npos) << r.error;
    // a header cut before its newline: nothing was ever accepted
    auto fresh = read_journal(job, "abc", lines[0].substr(0, 20));
    EXPECT_TRUE(fresh.error.empty());
    EXPECT_TRUE(fresh.fresh);
    EXPECT_EQ(fresh.keep, 0u);
}

TEST(JournalFormat, EventLinesAreParsedStrictlyAndIdsAreUnique) {
    Job job = casing();
    auto bad = read_journal(job, "abc",
                            joined(lines_of(job, {R"({"event":"failed","task":"T4","kind":5})"})));
    EXPECT_EQ(bad.error_line, 2u);
    EXPECT_NE(bad.error.find("\"kind\""), std::string::npos) << bad.error;
    auto twice =
        read_journal(job, "abc",
                     joined(lines_of(job, {R"({"event":"succeeded","task":"T1","id":1})",
                                           R"({"event":"succeeded","task":"T2","id":1})"})));
    EXPECT_EQ(twice.error_line, 3u);
    auto distinct =
        read_journal(job, "abc",
                     joined(lines_of(job, {R"({"event":"succeeded","task":"T1","id":1})",
                                           R"({"event":"succeeded","task":"T2","id":"1"})"})));
    EXPECT_TRUE(distinct.error.empty()) << distinct.error;
}

} // namespace
