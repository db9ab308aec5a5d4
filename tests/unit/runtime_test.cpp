// hrcplan::runtime's Cell as a library (hrcplan/runtime/cell.hpp): errors change
// nothing, ids are applied once, the journal rebuilds the state on resume (a torn
// last line dropped), and an observer sees every transition in order.
#include "test_util.hpp"

#include <hrcplan/runtime/cell.hpp>
#include <hrcplan/runtime/digest.hpp>
#include <hrcplan/runtime/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

using namespace hrcplan;
using namespace hrcplan::testing;
namespace rt = hrcplan::runtime;
namespace fs = std::filesystem;

namespace {

struct Casing {
    std::string text = slurp(source_path("models/casing-assembly.job"));
    Job job = parse_ok(text);
    std::string sha = rt::sha256_hex(text);
};

std::string temp_journal(const std::string& name) {
    fs::path p = fs::temp_directory_path() /
                 ("hrcplan-runtime-" + std::to_string(::getpid()) + "-" + name + ".journal");
    fs::remove(p);
    return p.string();
}

rt::Cell open_ok(const Casing& c, rt::CellOptions o = {}, rt::Observer* observer = nullptr) {
    auto cell = rt::Cell::open(c.job, c.sha, std::move(o), observer);
    if (!cell.ok())
        throw std::runtime_error(cell.error().message);
    return std::move(cell).value();
}

bool has_start(const std::vector<rt::Output>& out, const std::string& task) {
    for (const auto& o : out)
        if (auto s = std::get_if<rt::Start>(&o); s && s->task == task)
            return true;
    return false;
}

TEST(Runtime, OpenRefusesAJobSha256ThatIsNotOne) {
    // a wrong argument would silently turn off the journal's check that the job
    // file did not change
    Casing c;
    const std::string path = temp_journal("bad-sha");
    for (std::string sha : {std::string(), std::string("nothex"), c.sha.substr(1),
                            std::string(64, 'G'), c.sha + "0"}) {
        rt::CellOptions o;
        o.journal_path = path;
        auto cell = rt::Cell::open(c.job, sha, o);
        ASSERT_FALSE(cell.ok()) << sha;
        EXPECT_EQ(cell.error().kind, rt::ErrorKind::bad_argument);
        EXPECT_FALSE(fs::exists(path)) << "nothing is written for a refused open";
    }
    EXPECT_TRUE(rt::Cell::open(c.job, c.sha).ok());
}

TEST(Runtime, AnEventThatDoesNotFitIsAnErrorAndChangesNothing) {
    Casing c;
    rt::Cell cell = open_ok(c);
    ASSERT_TRUE(has_start(cell.opening(), "T1"));
    const State before = cell.state();
    auto r = cell.apply(Succeeded{"T5"}); // not running
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().kind, rt::ErrorKind::rejected);
    EXPECT_FALSE(r.error().message.empty());
    EXPECT_TRUE(cell.state() == before);
    EXPECT_EQ(cell.accepted(), 0u);
    auto unknown = cell.apply(ActorLost{"nobody"});
    ASSERT_FALSE(unknown.ok());
    EXPECT_TRUE(cell.state() == before);
    // and an event that fits is applied
    auto ok = cell.apply(Succeeded{"T1"});
    ASSERT_TRUE(ok.ok()) << ok.error().message;
    EXPECT_TRUE(has_start(ok.value(), "T2"));
    EXPECT_FALSE(cell.state() == before);
    EXPECT_EQ(cell.accepted(), 1u);
}

TEST(Runtime, ADuplicateIdIsAcknowledgedNotAppliedAgain) {
    Casing c;
    rt::Cell cell = open_ok(c);
    auto first = cell.apply(Succeeded{"T1"}, rt::EventId("e1"));
    ASSERT_TRUE(first.ok()) << first.error().message;
    ASSERT_FALSE(first.value().empty());
    EXPECT_EQ(first.value().front(), rt::Output(rt::Accepted{"e1"}));
    const State after = cell.state();
    auto again = cell.apply(Succeeded{"T1"}, rt::EventId("e1"));
    ASSERT_TRUE(again.ok()) << again.error().message;
    EXPECT_EQ(again.value(), std::vector<rt::Output>{rt::Duplicate{"e1"}});
    EXPECT_TRUE(cell.state() == after);
    EXPECT_EQ(cell.accepted(), 1u);
    // without the id it is applied, and refused by the core (T1 is done)
    EXPECT_FALSE(cell.apply(Succeeded{"T1"}).ok());
}

TEST(Runtime, TheSameIdForAnotherEventIsAnError) {
    Casing c;
    rt::Cell cell = open_ok(c);
    ASSERT_TRUE(cell.apply(Succeeded{"T1"}, rt::EventId(7)).ok());
    const State after = cell.state();
    auto other = cell.apply(Succeeded{"T2"}, rt::EventId(7));
    ASSERT_FALSE(other.ok());
    EXPECT_EQ(other.error().kind, rt::ErrorKind::id_reused);
    EXPECT_NE(other.error().message.find("the id 7 was already used"), std::string::npos)
        << other.error().message;
    EXPECT_TRUE(cell.state() == after);
    // ids compare type and all: "7" is another id than 7
    auto text = cell.apply(Succeeded{"T2"}, rt::EventId("7"));
    ASSERT_TRUE(text.ok()) << text.error().message;
    EXPECT_EQ(text.value().front(), rt::Output(rt::Accepted{"7"}));
    EXPECT_EQ(rt::EventId(7), rt::EventId(std::uint64_t{7}));
    EXPECT_NE(rt::EventId(-1), rt::EventId(std::uint64_t(-1)));
}

// the first task a transition's outputs start
std::string first_start(const std::vector<rt::Output>& out) {
    for (const auto& o : out)
        if (auto s = std::get_if<rt::Start>(&o))
            return s->task;
    return "";
}

// a journal of three accepted events (two with ids); the cell's state after them
State write_three(const Casing& c, const std::string& path) {
    rt::CellOptions o;
    o.journal_path = path;
    rt::Cell cell = open_ok(c, o);
    EXPECT_TRUE(cell.apply(Succeeded{"T1"}, rt::EventId("a")).ok());
    auto second = cell.apply(Succeeded{"T2"});
    EXPECT_TRUE(second.ok());
    auto third = cell.apply(Succeeded{first_start(second.value())}, rt::EventId(3));
    EXPECT_TRUE(third.ok()) << (third.ok() ? "" : third.error().message);
    EXPECT_EQ(cell.accepted(), 3u);
    // a second cell on the same journal stops at once: it is locked
    rt::CellOptions again = o;
    again.resume = true;
    auto locked = rt::Cell::open(c.job, c.sha, again);
    EXPECT_FALSE(locked.ok());
    if (!locked.ok())
        EXPECT_EQ(locked.error().kind, rt::ErrorKind::journal_in_use);
    return cell.state();
}

rt::CellOptions resume_of(const std::string& path) {
    rt::CellOptions o;
    o.journal_path = path;
    o.resume = true;
    return o;
}

TEST(Runtime, AJournalThenAResumeGivesTheSameState) {
    Casing c;
    const std::string path = temp_journal("resume");
    const State recorded = write_three(c, path);
    // a fresh open of a journal with something in it is refused
    rt::CellOptions fresh;
    fresh.journal_path = path;
    auto refused = rt::Cell::open(c.job, c.sha, fresh);
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.error().kind, rt::ErrorKind::journal_exists);
    // resumed: the same state, the same count, the ids remembered
    rt::Cell cell = open_ok(c, resume_of(path));
    EXPECT_TRUE(cell.state() == recorded);
    EXPECT_EQ(cell.accepted(), 3u);
    ASSERT_FALSE(cell.opening().empty());
    EXPECT_EQ(cell.opening().front(), rt::Output(rt::Resumed{3}));
    EXPECT_TRUE(std::holds_alternative<rt::Running>(cell.opening().back()));
    auto dup = cell.apply(Succeeded{"T1"}, rt::EventId("a"));
    ASSERT_TRUE(dup.ok());
    EXPECT_EQ(dup.value(), std::vector<rt::Output>{rt::Duplicate{"a"}});
    fs::remove(path);
}

TEST(Runtime, AResumeRefusesAJournalOfAnotherText) {
    Casing c;
    const std::string path = temp_journal("other-text");
    write_three(c, path);
    auto other = rt::Cell::open(c.job, rt::sha256_hex(c.text + "\n"), resume_of(path));
    ASSERT_FALSE(other.ok());
    EXPECT_EQ(other.error().kind, rt::ErrorKind::journal_damaged);
    EXPECT_NE(other.error().message.find(path + ":1: the journal was written for another text"),
              std::string::npos)
        << other.error().message;
    fs::remove(path);
}

TEST(Runtime, ATornLastLineIsDroppedOnResume) {
    Casing c;
    const std::string path = temp_journal("torn");
    const State recorded = write_three(c, path);
    const auto size = fs::file_size(path);
    {
        // a crash in the middle of the fourth line's write: no newline
        std::ofstream out(path, std::ios::app | std::ios::binary);
        out << R"({"event":"succeeded","task":"T)";
    }
    ASSERT_GT(fs::file_size(path), size);
    rt::Cell cell = open_ok(c, resume_of(path));
    ASSERT_NE(cell.journal(), nullptr);
    EXPECT_EQ(cell.journal()->torn_line(), 5u);
    EXPECT_EQ(fs::file_size(path), size); // cut off the file
    EXPECT_TRUE(cell.state() == recorded);
    EXPECT_EQ(cell.accepted(), 3u);
    // and the journal goes on after the cut: a fourth event, then a resume of four
    std::string running;
    for (NodeId x = 0; x < cell.state().node_count(); ++x)
        if (cell.state().status(x) == Status::running)
            running = std::string(node_name(cell.state(), x));
    ASSERT_FALSE(running.empty());
    ASSERT_TRUE(cell.apply(Succeeded{running}).ok());
    const State four = cell.state();
    cell = open_ok(c); // closes the journal (and its lock)
    rt::Cell again = open_ok(c, resume_of(path));
    EXPECT_EQ(again.accepted(), 4u);
    EXPECT_TRUE(again.state() == four);
    fs::remove(path);
}

// every call, as text, in order
struct Recorder final : rt::Observer {
    std::vector<std::string> calls;
    std::vector<std::vector<rt::Output>> outputs;
    void on_transition(const rt::Transition& t) override {
        std::string line = "transition " + std::to_string(t.sequence) + " " +
                           (t.event ? describe(*t.event) : std::string("open")) +
                           (t.replayed ? " replayed" : "") + (t.before ? " before" : "");
        calls.push_back(line);
        outputs.emplace_back(t.outputs.begin(), t.outputs.end());
        EXPECT_NE(t.after, nullptr);
    }
    void on_refused(const Event& e, const rt::EventId* id, const rt::Error* error,
                    const rt::Duplicate* duplicate) override {
        calls.push_back("refused " + describe(e) + (id ? " " + id->text() : std::string()) +
                        (error ? " error" : "") + (duplicate ? " duplicate" : ""));
    }
};

TEST(Runtime, TheObserverSeesEveryTransitionInOrder) {
    Casing c;
    const std::string path = temp_journal("observer");
    Recorder rec;
    std::vector<std::vector<rt::Output>> returned;
    {
        rt::CellOptions o;
        o.journal_path = path;
        rt::Cell cell = open_ok(c, o, &rec);
        returned.push_back(cell.opening());
        auto a = cell.apply(Succeeded{"T1"}, rt::EventId("x"));
        ASSERT_TRUE(a.ok());
        returned.push_back(a.value());
        EXPECT_FALSE(cell.apply(Succeeded{"T9"}).ok());
        EXPECT_TRUE(cell.apply(Succeeded{"T1"}, rt::EventId("x")).ok());
        auto b = cell.apply(Succeeded{"T2"});
        ASSERT_TRUE(b.ok());
        returned.push_back(b.value());
    }
    EXPECT_EQ(rec.calls, (std::vector<std::string>{
                             "transition 0 open",
                             "transition 1 succeeded(T1) before",
                             "refused succeeded(T9) error",
                             "refused succeeded(T1) \"x\" duplicate",
                             "transition 2 succeeded(T2) before",
                         }));
    EXPECT_EQ(rec.outputs, returned); // what apply returned, as it returned it
    // a resume: every event of the journal, replayed, then the opening
    Recorder again;
    std::ostringstream log;
    rt::StreamLogger logger(log);
    {
        rt::Cell cell = open_ok(c, resume_of(path), &again);
        cell.set_observer(&logger);
        EXPECT_FALSE(cell.apply(Succeeded{"T1"}).ok());
    }
    EXPECT_EQ(again.calls, (std::vector<std::string>{
                               "transition 1 succeeded(T1) replayed before",
                               "transition 2 succeeded(T2) replayed before",
                               "transition 2 open",
                           }));
    EXPECT_TRUE(again.outputs[0].empty());
    EXPECT_EQ(log.str().rfind("refused succeeded(T1): ", 0), 0u) << log.str();
    fs::remove(path);
}

TEST(Runtime, TheStreamLoggerWritesALinePerTransition) {
    Casing c;
    std::ostringstream log;
    rt::StreamLogger logger(log);
    rt::Cell cell = open_ok(c, {}, &logger);
    ASSERT_TRUE(cell.apply(Succeeded{"T1"}, rt::EventId(1)).ok());
    EXPECT_EQ(log.str(), "#0 open: scenario " + describe(c.job, full_scenario(c.job)) +
                             "; start T1 on H (Start the job)\n"
                             "#1 succeeded(T1) [id 1]: accepted 1; start T2 on H (Pick and place "
                             "casing)\n");
}

TEST(Runtime, TheCodecWritesTheLineProtocol) {
    EXPECT_EQ(rt::to_json(rt::Output(rt::Accepted{"e"}), 4).dump(),
              R"({"event":"accepted","id":"e","line":4})");
    EXPECT_EQ(rt::to_json(rt::Output(rt::Duplicate{std::uint64_t(-1)})).dump(),
              R"({"event":"duplicate","id":18446744073709551615})");
    auto j = nlohmann::json::parse(R"({"event":"succeeded","task":"T1","id":-3})");
    auto id = rt::event_id(j);
    ASSERT_TRUE(id);
    EXPECT_EQ(*id, rt::EventId(-3));
    EXPECT_EQ(rt::to_json(*id), j["id"]);
    EXPECT_FALSE(rt::event_id(nlohmann::json::parse(R"({"id":1.5})")));
}

} // namespace
