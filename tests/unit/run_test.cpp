// hrcplan run as a process: the line protocol, bad input, and the journal under
// SIGKILL at random points: every accepted event survives, the resumed run ends
// where an uninterrupted one does, and a bit flipped in what was accepted is
// refused rather than resumed from.
#include "run_support.hpp"

#include <hrcplan/scheduler.hpp>

#include <nlohmann/json.hpp>

#include <csignal>
#include <filesystem>
#include <random>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

std::vector<std::string> journal_events(const std::string& path) {
    std::vector<std::string> out;
    std::istringstream s(slurp(path));
    std::string l;
    bool header = true;
    while (std::getline(s, l)) {
        if (header) {
            header = false;
            continue;
        }
        auto j = nlohmann::json::parse(l);
        j.erase("crc"); // each line's checksum
        out.push_back(j.dump());
    }
    return out;
}

std::string temp_path(const std::string& name) {
    return (std::filesystem::temp_directory_path() /
            ("hrcplan-run-" + std::to_string(getpid()) + "-" + name))
        .string();
}

TEST(Run, TheLineProtocolAssignsReportsAndRejectsBadInputWithoutChangingState) {
    Child c({binary(), "run", source_path("models/casing-assembly.job")});
    c.send("{\"event\":\"succeeded\",\"task\":\"T2\"}"); // T2 is not running
    c.send("not json");
    c.send("{\"event\":\"teleported\"}");
    c.send("{\"event\":\"succeeded\",\"task\":\"T1\"}");
    c.close_input();
    auto lines = c.lines();
    EXPECT_EQ(c.wait_exit(), 0);
    std::vector<nlohmann::json> js;
    for (const auto& l : lines)
        js.push_back(nlohmann::json::parse(l));
    ASSERT_GE(js.size(), 6u);
    EXPECT_EQ(js[0]["event"], "scenario");
    EXPECT_EQ(js[1]["event"], "start");
    EXPECT_EQ(js[1]["task"], "T1");
    EXPECT_EQ(js[2]["event"], "error");
    EXPECT_EQ(js[2]["line"], 1);
    EXPECT_NE(js[2]["message"].get<std::string>().find("T2 is not running"), std::string::npos);
    EXPECT_EQ(js[3]["event"], "error");
    EXPECT_EQ(js[4]["event"], "error");
    // the state was unchanged: T1 still runs and its success starts T2
    EXPECT_EQ(js[5]["event"], "start");
    EXPECT_EQ(js[5]["task"], "T2");
}

TEST(Run, AKilledRunResumesFromItsJournalWithNothingAcceptedLost) {
    const auto events = casing_events();
    ASSERT_GT(events.size(), 8u);
    // the uninterrupted run
    std::string ref_journal = temp_path("ref.journal");
    std::filesystem::remove(ref_journal);
    std::vector<std::string> reference;
    {
        Child c(
            {binary(), "run", source_path("models/casing-assembly.job"), "--journal", ref_journal});
        for (const auto& e : events)
            c.send(e);
        c.close_input();
        reference = c.lines();
        EXPECT_EQ(c.wait_exit(), 0);
    }
    ASSERT_FALSE(reference.empty());
    EXPECT_EQ(nlohmann::json::parse(reference.back())["event"], "finished");
    EXPECT_EQ(journal_events(ref_journal), events);
    std::mt19937 rng(20261213);
    for (int round = 0; round < 12; ++round) {
        std::string journal = temp_path("kill.journal");
        std::filesystem::remove(journal);
        std::size_t sent = std::uniform_int_distribution<std::size_t>(0, events.size())(rng);
        {
            Child c(
                {binary(), "run", source_path("models/casing-assembly.job"), "--journal", journal});
            for (std::size_t i = 0; i < sent; ++i)
                c.send(events[i]);
            // kill at a random moment: before, during or after it handles what was sent
            std::this_thread::sleep_for(
                std::chrono::microseconds(std::uniform_int_distribution<int>(0, 3000)(rng)));
            c.kill9();
            c.wait_exit();
        }
        auto accepted = journal_events(journal);
        ASSERT_LE(accepted.size(), sent);
        // what is in the journal is a prefix of what was sent: nothing reordered, nothing made up
        EXPECT_TRUE(std::equal(accepted.begin(), accepted.end(), events.begin()))
            << "round " << round;
        // a flipped bit anywhere in what was accepted is refused, naming the
        // line, never resumed from: a copy of the journal with one bit changed
        if (std::string bytes = slurp(journal); bytes.rfind('\n') != std::string::npos) {
            auto complete = bytes.rfind('\n');
            std::size_t at = std::uniform_int_distribution<std::size_t>(0, complete)(rng);
            bytes[at] =
                static_cast<char>(bytes[at] ^ (1 << std::uniform_int_distribution<int>(0, 7)(rng)));
            std::string flipped = journal + ".flipped";
            std::ofstream(flipped, std::ios::binary | std::ios::trunc) << bytes;
            Child f({binary(), "run", source_path("models/casing-assembly.job"), "--journal",
                     flipped, "--resume"});
            f.close_input();
            auto out = f.lines();
            EXPECT_EQ(f.wait_exit(), 1) << "round " << round << ", byte " << at;
            EXPECT_TRUE(out.empty())
                << "round " << round << ": " << (out.empty() ? "" : out.front());
            std::filesystem::remove(flipped);
        }
        // resume and send the rest
        Child c({binary(), "run", source_path("models/casing-assembly.job"), "--journal", journal,
                 "--resume"});
        for (std::size_t i = accepted.size(); i < events.size(); ++i)
            c.send(events[i]);
        c.close_input();
        auto lines = c.lines();
        EXPECT_EQ(c.wait_exit(), 0) << "round " << round;
        ASSERT_FALSE(lines.empty());
        auto first = nlohmann::json::parse(lines.front());
        EXPECT_EQ(first["event"], "resumed");
        EXPECT_EQ(first["events"], accepted.size());
        EXPECT_EQ(lines.back(), reference.back())
            << "round " << round; // finished, as uninterrupted
        EXPECT_EQ(journal_events(journal), events) << "round " << round;
        // no line reports an error: every resent event fitted the rebuilt state
        for (const auto& l : lines)
            EXPECT_NE(nlohmann::json::parse(l)["event"], "error") << l;
    }
}

TEST(Run, ResumeNeedsAJournalOfThisJobAndAFreshRunAFreshJournal) {
    std::string journal = temp_path("other.journal");
    std::ofstream(journal) << "{\"job\":\"other\",\"scenario\":{\"present\":[],\"levels\":{}}}\n";
    Child c({binary(), "run", source_path("models/casing-assembly.job"), "--journal", journal,
             "--resume"});
    c.close_input();
    c.lines();
    EXPECT_EQ(c.wait_exit(), 1);
    Child d({binary(), "run", source_path("models/casing-assembly.job"), "--journal", journal});
    d.close_input();
    d.lines();
    EXPECT_EQ(d.wait_exit(), 2); // it exists: --resume or another path
}

} // namespace

namespace {

std::vector<std::string> kinds_of(const std::vector<std::string>& lines) {
    std::vector<std::string> k;
    for (const auto& l : lines)
        k.push_back(nlohmann::json::parse(l).value("event", ""));
    return k;
}

TEST(Run, AnEventWithAnIdIsAcknowledgedAndAppliedOnceEvenAcrossAResume) {
    std::string journal = temp_path("ids.journal");
    std::filesystem::remove(journal);
    {
        Child c({binary(), "run", source_path("models/casing-assembly.job"), "--journal", journal});
        c.send(R"({"event":"succeeded","task":"T1","id":"e1"})");
        c.send(R"({"event":"succeeded","task":"T1","id":"e1"})");
        c.send(R"({"event":"succeeded","task":"T9","id":7})");
        c.send(R"({"event":"succeeded","task":"T2","id":{"no":1}})");
        c.close_input();
        auto lines = c.lines();
        EXPECT_EQ(c.wait_exit(), 0);
        EXPECT_EQ(kinds_of(lines),
                  (std::vector<std::string>{"scenario", "start", "accepted", "start", "duplicate",
                                            "error", "error"}));
        EXPECT_EQ(nlohmann::json::parse(lines[5])["id"], 7); // an error names the event's id
        EXPECT_EQ(nlohmann::json::parse(lines[6]).value("message", ""),
                  "\"id\" is a string or an integer");
    }
    // the journal keeps the id: after a resume the same event is still a repeat
    Child c({binary(), "run", source_path("models/casing-assembly.job"), "--journal", journal,
             "--resume"});
    c.send(R"({"event":"succeeded","task":"T1","id":"e1"})");
    c.send(R"({"event":"succeeded","task":"T2","id":"e2"})");
    c.close_input();
    auto lines = c.lines();
    EXPECT_EQ(c.wait_exit(), 0);
    ASSERT_GE(lines.size(), 4u);
    EXPECT_EQ(kinds_of(lines)[0], "resumed");
    EXPECT_EQ(kinds_of(lines)[2], "duplicate");
    EXPECT_EQ(kinds_of(lines)[3], "accepted");
    std::filesystem::remove(journal);
}

} // namespace
