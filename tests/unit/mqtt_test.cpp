// The MQTT bridge against a real broker: the test starts its own mosquitto on
// 127.0.0.1 with a port of its own (and persistence, as a cell would run it),
// drives the casing job through `hrcplan run --mqtt`, restarts the broker in the
// middle, and checks that what comes out is exactly what the same events give
// over standard input.
#include "loopback.hpp"
#include "run_support.hpp"

#include <mosquitto.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <thread>

using namespace hrcplan;
using namespace hrcplan::testing;
using namespace std::chrono_literals;

namespace {

namespace fs = std::filesystem;

// mosquitto on 127.0.0.1:port, persistent, in a directory of its own.
struct Broker {
    fs::path dir;
    int port;
    pid_t pid = -1;

    Broker() : port(free_port()) {
        dir = fs::temp_directory_path() /
              ("hrcplan-mqtt-" + std::to_string(getpid()) + "-" + std::to_string(port));
        fs::create_directories(dir);
        // run as root, mosquitto drops to its own user: the directory must be writable for it
        fs::permissions(dir, fs::perms::all);
        std::ofstream(dir / "mosquitto.conf")
            << "listener " << port << " 127.0.0.1\n"
            << "allow_anonymous true\n"
            << "persistence true\n"
            << "persistence_location " << dir.string() << "/\n"
            << "set_tcp_nodelay true\n"
            << "log_dest file " << (dir / "broker.log").string() << "\n";
        fs::permissions(dir / "mosquitto.conf", fs::perms::all);
        start();
    }
    void start() {
        pid = fork();
        if (pid == 0) {
            execlp("mosquitto", "mosquitto", "-c", (dir / "mosquitto.conf").c_str(),
                   static_cast<char*>(nullptr));
            _exit(127);
        }
        for (int i = 0; i < 200 && !port_open(port); ++i)
            std::this_thread::sleep_for(25ms);
        ASSERT_TRUE(port_open(port)) << "mosquitto did not start on port " << port;
    }
    void stop() {
        if (pid > 0) {
            kill(pid, SIGTERM); // saves its database, as a broker restarted for maintenance does
            int status = 0;
            waitpid(pid, &status, 0);
        }
        pid = -1;
    }
    void restart() {
        stop();
        start();
    }
    ~Broker() {
        stop();
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
};

// A test client: a persistent session that collects what it receives.
struct Client {
    mosquitto* m = nullptr;
    std::mutex mu;
    std::condition_variable cv;
    std::vector<std::pair<std::string, std::string>> got; ///< topic, payload
    int connects = 0;
    int acked = 0; ///< PUBACKs received
    int published = 0;
    std::vector<std::string> subscriptions;

    Client(int port, const std::string& id, std::vector<std::string> subs)
        : subscriptions(std::move(subs)) {
        mosquitto_lib_init();
        m = mosquitto_new(id.c_str(), false, this);
        mosquitto_reconnect_delay_set(m, 1, 1, false);
        mosquitto_connect_callback_set(m, [](mosquitto* mq, void* self, int rc) {
            auto* c = static_cast<Client*>(self);
            if (rc)
                return;
            for (const auto& s : c->subscriptions)
                mosquitto_subscribe(mq, nullptr, s.c_str(), 1);
            std::lock_guard l(c->mu);
            ++c->connects;
            c->cv.notify_all();
        });
        mosquitto_message_callback_set(m, [](mosquitto*, void* self, const mosquitto_message* msg) {
            auto* c = static_cast<Client*>(self);
            std::lock_guard l(c->mu);
            c->got.emplace_back(msg->topic, std::string(static_cast<const char*>(msg->payload),
                                                        static_cast<std::size_t>(msg->payloadlen)));
            c->cv.notify_all();
        });
        mosquitto_publish_callback_set(m, [](mosquitto*, void* self, int) {
            auto* c = static_cast<Client*>(self);
            std::lock_guard l(c->mu);
            ++c->acked;
            c->cv.notify_all();
        });
        EXPECT_EQ(mosquitto_connect(m, "127.0.0.1", port, 10), MOSQ_ERR_SUCCESS);
        mosquitto_loop_start(m);
        wait_connects(1);
    }
    void wait_connects(int n) {
        std::unique_lock l(mu);
        EXPECT_TRUE(cv.wait_for(l, 20s, [&] { return connects >= n; }))
            << "the test client did not connect";
    }
    // publishes and waits until the broker has it (PUBACK)
    void publish(const std::string& topic, const std::string& payload, bool retain = false) {
        {
            std::lock_guard l(mu);
            ++published;
        }
        EXPECT_EQ(mosquitto_publish(m, nullptr, topic.c_str(), static_cast<int>(payload.size()),
                                    payload.data(), 1, retain),
                  MOSQ_ERR_SUCCESS);
        std::unique_lock l(mu);
        EXPECT_TRUE(cv.wait_for(l, 20s, [&] { return acked >= published; }))
            << "no PUBACK for " << payload;
    }
    // waits until some message on `topic` satisfies pred
    bool wait_for(const std::string& topic, const std::function<bool(const nlohmann::json&)>& pred,
                  std::chrono::seconds limit = 20s) {
        std::unique_lock l(mu);
        return cv.wait_for(l, limit, [&] {
            for (const auto& [t, p] : got)
                if (t == topic) {
                    auto j = nlohmann::json::parse(p, nullptr, false);
                    if (!j.is_discarded() && pred(j))
                        return true;
                }
            return false;
        });
    }
    // the lines on a topic, each once (by "run" and "seq", as a subscriber must:
    // QoS 1 may deliver twice), without those two
    std::vector<std::string> on(const std::string& topic) {
        std::lock_guard l(mu);
        std::vector<std::string> out;
        std::set<std::pair<std::string, std::uint64_t>> seen;
        for (const auto& [t, p] : got)
            if (t == topic) {
                auto j = nlohmann::json::parse(p);
                EXPECT_TRUE(j.contains("seq") && j.contains("run")) << p;
                if (!seen.emplace(j.value("run", ""), j.value("seq", std::uint64_t{0})).second)
                    continue;
                j.erase("seq");
                j.erase("run");
                out.push_back(j.dump());
            }
        return out;
    }
    ~Client() {
        mosquitto_disconnect(m);
        mosquitto_loop_stop(m, true);
        mosquitto_destroy(m);
        mosquitto_lib_cleanup();
    }
};

// What `hrcplan run` writes over standard input for these event lines.
std::vector<std::string> over_stdin(const std::vector<std::string>& events) {
    Child c({binary(), "run", source_path("models/casing-assembly.job")});
    for (const auto& e : events)
        c.send(e);
    c.close_input();
    auto lines = c.lines();
    EXPECT_EQ(c.wait_exit(), 0);
    return lines;
}

std::string with_id(const std::string& event, int id) {
    auto j = nlohmann::json::parse(event);
    j["id"] = id;
    return j.dump();
}

TEST(Mqtt, TheCasingJobRunsThroughARealBrokerThatRestartsInTheMiddle) {
    Broker broker;
    const std::string p = "cell/test" + std::to_string(broker.port);
    Client monitor(broker.port, "monitor-" + std::to_string(broker.port),
                   {p + "/schedule", p + "/actor/+", p + "/status"});
    Child bridge({binary(), "run", source_path("models/casing-assembly.job"), "--mqtt",
                  "127.0.0.1:" + std::to_string(broker.port), "--topic-prefix", p});
    ASSERT_TRUE(monitor.wait_for(p + "/status", [](const auto& j) {
        return j.value("status", "") == "online";
    })) << "the bridge did not come online";
    ASSERT_TRUE(monitor.wait_for(p + "/schedule",
                                 [](const auto& j) { return j.value("event", "") == "start"; }));

    auto events = casing_events();
    ASSERT_GT(events.size(), 6u);
    std::vector<std::string> sent;
    const std::size_t restart_at = events.size() / 2;
    for (std::size_t i = 0; i < events.size(); ++i) {
        if (i == restart_at) {
            broker.restart();
            monitor.wait_connects(2);
        }
        const int id = static_cast<int>(i) + 1;
        sent.push_back(with_id(events[i], id));
        monitor.publish(p + "/events", sent.back());
        ASSERT_TRUE(monitor.wait_for(p + "/schedule",
                                     [&](const auto& j) {
                                         return j.value("event", "") == "accepted" &&
                                                j.value("id", 0) == id;
                                     }))
            << "no acknowledgement of event " << id << ": " << sent.back();
    }
    ASSERT_TRUE(monitor.wait_for(
        p + "/status", [](const auto& j) { return j.value("status", "") == "finished"; }));
    EXPECT_EQ(bridge.wait_exit(), 0) << "the bridge ends when the job does";

    // every line, in order, as over standard input (the bridge logs them on stdout too)
    auto expected = over_stdin(sent);
    auto published = monitor.on(p + "/schedule");
    EXPECT_EQ(published, expected);
    EXPECT_EQ(bridge.lines(), expected);
    EXPECT_EQ(nlohmann::json::parse(published.back()).value("event", ""), "finished");
    // and each actor's own topic carries exactly its assignments
    for (const std::string actor : {"H", "R"}) {
        std::vector<std::string> starts;
        for (const auto& l : expected) {
            auto j = nlohmann::json::parse(l);
            if (j["event"] == "start" && j["actor"] == actor)
                starts.push_back(l);
        }
        EXPECT_FALSE(starts.empty());
        EXPECT_EQ(monitor.on(p + "/actor/" + actor), starts) << actor;
    }
}

TEST(Mqtt, ARepeatedEventIsAcknowledgedOnceAndBadInputLeavesTheStateAlone) {
    Broker broker;
    const std::string p = "cell/dup" + std::to_string(broker.port);
    Client monitor(broker.port, "monitor-" + std::to_string(broker.port),
                   {p + "/schedule", p + "/status"});
    Child bridge({binary(), "run", source_path("models/casing-assembly.job"), "--mqtt",
                  "127.0.0.1:" + std::to_string(broker.port), "--topic-prefix", p});
    ASSERT_TRUE(monitor.wait_for(p + "/schedule",
                                 [](const auto& j) { return j.value("task", "") == "T1"; }));
    monitor.publish(p + "/events", R"({"event":"succeeded","task":"T1","id":"a"})");
    monitor.publish(p + "/events",
                    R"({"event":"succeeded","task":"T1","id":"a"})"); // QoS 1 may deliver twice
    monitor.publish(p + "/events", "not json");
    monitor.publish(p + "/events", R"({"event":"succeeded","task":"T9","id":"b"})");
    ASSERT_TRUE(
        monitor.wait_for(p + "/schedule", [](const auto& j) { return j.value("id", "") == "b"; }));
    // SIGTERM ends it cleanly: exit 0, and it says it is offline before it goes
    kill(bridge.pid, SIGTERM);
    EXPECT_EQ(bridge.wait_exit(), 0);
    EXPECT_TRUE(monitor.wait_for(p + "/status",
                                 [](const auto& j) { return j.value("status", "") == "offline"; }));
    std::vector<std::string> kinds;
    for (const auto& l : monitor.on(p + "/schedule"))
        kinds.push_back(nlohmann::json::parse(l).value("event", ""));
    // T1 done once, T2 started once; the repeat, the garbage and T9 change nothing
    EXPECT_EQ(kinds, (std::vector<std::string>{"scenario", "start", "accepted", "start",
                                               "duplicate", "error", "error"}));
}

TEST(Mqtt, AFreshRunIgnoresEventsLeftForAnEarlierRunAndResumeTakesThem) {
    Broker broker;
    const std::string p = "cell/stale" + std::to_string(broker.port);
    const std::string journal =
        (fs::temp_directory_path() / ("hrcplan-mqtt-journal-" + std::to_string(broker.port)))
            .string();
    fs::remove(journal);
    Client monitor(broker.port, "monitor-" + std::to_string(broker.port), {p + "/schedule"});
    auto bridge_args = [&](bool resume) {
        std::vector<std::string> a{binary(),
                                   "run",
                                   source_path("models/casing-assembly.job"),
                                   "--mqtt",
                                   "127.0.0.1:" + std::to_string(broker.port),
                                   "--topic-prefix",
                                   p,
                                   "--journal",
                                   journal};
        if (resume)
            a.push_back("--resume");
        return a;
    };
    {
        Child first(bridge_args(false));
        ASSERT_TRUE(monitor.wait_for(p + "/schedule",
                                     [](const auto& j) { return j.value("task", "") == "T1"; }));
        first.kill9(); // a crash: its session stays on the broker
        first.wait_exit();
    }
    // published while no bridge runs: the broker keeps it for the crashed session
    monitor.publish(p + "/events", R"({"event":"succeeded","task":"T1","id":1})");
    {
        Child resumed(bridge_args(true));
        ASSERT_TRUE(monitor.wait_for(p + "/schedule", [](const auto& j) {
            return j.value("id", 0) == 1;
        })) << "the resumed run did not get the event published while it was down";
        resumed.kill9();
        resumed.wait_exit();
    }
    monitor.publish(p + "/events", R"({"event":"succeeded","task":"T2","id":2})");
    fs::remove(journal);
    {
        Child fresh(bridge_args(false));
        auto scenarios = [&] {
            int n = 0;
            for (const auto& l : monitor.on(p + "/schedule"))
                n += nlohmann::json::parse(l).value("event", "") == "scenario";
            return n;
        };
        for (int i = 0; i < 1000 && scenarios() < 2; ++i)
            std::this_thread::sleep_for(20ms);
        ASSERT_EQ(scenarios(), 2) << "the fresh run did not come up";
        // a probe: once it is acknowledged, anything the broker held was delivered before it
        monitor.publish(p + "/events", R"({"event":"succeeded","task":"T1","id":3})");
        ASSERT_TRUE(monitor.wait_for(p + "/schedule", [](const auto& j) {
            return j.value("event", "") == "accepted" && j.value("id", 0) == 3;
        })) << "the fresh run starts over at T1";
        fresh.kill9();
        fresh.wait_exit();
        auto lines = fresh.lines();
        ASSERT_FALSE(lines.empty());
        for (const auto& l : lines)
            EXPECT_EQ(l.find("\"id\":2"), std::string::npos)
                << "a fresh run took a stale event: " << l;
    }
    fs::remove(journal);
}

// The exit code of a child that must end by itself; one that is still running
// after `limit` (it would serve for ever) is killed and gives -1000.
int exit_within(Child& c, std::chrono::seconds limit) {
    auto until = std::chrono::steady_clock::now() + limit;
    int status = 0;
    while (waitpid(c.pid, &status, WNOHANG) == 0) {
        if (std::chrono::steady_clock::now() > until) {
            c.kill9();
            c.wait_exit();
            return -1000;
        }
        std::this_thread::sleep_for(20ms);
    }
    c.reaped = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

TEST(Mqtt, ARetainedMessageOnTheEventsTopicIsAnErrorNotAnEventOfTheRun) {
    Broker broker;
    const std::string p = "cell/retained" + std::to_string(broker.port);
    Client monitor(broker.port, "monitor-" + std::to_string(broker.port), {p + "/schedule"});
    // left by someone long ago: the broker gives it to every new subscriber
    monitor.publish(p + "/events", R"({"event":"succeeded","task":"T1"})", true);
    Child bridge({binary(), "run", source_path("models/casing-assembly.job"), "--mqtt",
                  "127.0.0.1:" + std::to_string(broker.port), "--topic-prefix", p});
    ASSERT_TRUE(monitor.wait_for(p + "/schedule", [](const auto& j) {
        return j.value("event", "") == "error" &&
               j.value("message", "").find("retained") != std::string::npos;
    })) << "no error for the retained message";
    // T1 still runs: its success, now sent, is accepted and starts T2
    monitor.publish(p + "/events", R"({"event":"succeeded","task":"T1","id":7})");
    ASSERT_TRUE(monitor.wait_for(p + "/schedule", [](const auto& j) {
        return j.value("event", "") == "start" && j.value("task", "") == "T2";
    }));
    std::vector<std::string> kinds;
    for (const auto& l : monitor.on(p + "/schedule"))
        kinds.push_back(nlohmann::json::parse(l).value("event", "") + " " +
                        nlohmann::json::parse(l).value("task", ""));
    EXPECT_EQ(kinds, (std::vector<std::string>{"scenario ", "start T1", "error ", "accepted ",
                                               "start T2"}));
    kill(bridge.pid, SIGTERM);
    EXPECT_EQ(bridge.wait_exit(), 0);
}

TEST(Mqtt, ASecondBridgeOnTheSameTopicsIsRefusedAndATakeOverIsVisible) {
    Broker broker;
    const std::string p = "cell/two" + std::to_string(broker.port);
    Client monitor(broker.port, "monitor-" + std::to_string(broker.port), {p + "/schedule"});
    const std::vector<std::string> args{binary(),
                                        "run",
                                        source_path("models/casing-assembly.job"),
                                        "--mqtt",
                                        "127.0.0.1:" + std::to_string(broker.port),
                                        "--topic-prefix",
                                        p};
    Child first(args);
    std::string first_run; // the first bridge's run id, on each of its messages
    ASSERT_TRUE(monitor.wait_for(p + "/schedule", [&first_run](const auto& j) {
        first_run = j.value("run", "");
        return j.value("task", "") == "T1";
    }));
    {
        // the same job, the same topics and client id: refused before it connects as a bridge
        Child second(args);
        EXPECT_EQ(exit_within(second, 60s), 2);
        EXPECT_TRUE(second.lines().empty());
    }
    // the first one still serves alone
    monitor.publish(p + "/events", R"({"event":"succeeded","task":"T1","id":1})");
    ASSERT_TRUE(monitor.wait_for(p + "/schedule", [](const auto& j) {
        return j.value("event", "") == "accepted" && j.value("id", 0) == 1;
    }));
    // --take-over starts anyway, says so, and the first one stops, saying why
    auto take = args;
    take.push_back("--take-over");
    Child third(take);
    EXPECT_EQ(exit_within(first, 60s), 2);
    auto lines = first.lines();
    ASSERT_FALSE(lines.empty());
    auto last = nlohmann::json::parse(lines.back());
    EXPECT_EQ(last["event"], "error") << lines.back();
    EXPECT_NE(last.value("message", "").find("took over"), std::string::npos) << lines.back();
    // SIGTERM once the third serves (its own messages come): sent earlier, it could
    // arrive before its handler is in place, and end it by the signal (a CI run saw -15)
    ASSERT_TRUE(monitor.wait_for(p + "/schedule", [&first_run](const auto& j) {
        const std::string run = j.value("run", "");
        return !run.empty() && run != first_run;
    }));
    kill(third.pid, SIGTERM);
    EXPECT_EQ(exit_within(third, 60s), 0);
}

TEST(Mqtt, AnEventNestedOneHundredThousandDeepIsAnErrorAndTheBridgeServesOn) {
    Broker broker;
    const std::string p = "cell/deep" + std::to_string(broker.port);
    Client monitor(broker.port, "monitor-" + std::to_string(broker.port), {p + "/schedule"});
    Child bridge({binary(), "run", source_path("models/casing-assembly.job"), "--mqtt",
                  "127.0.0.1:" + std::to_string(broker.port), "--topic-prefix", p});
    ASSERT_TRUE(monitor.wait_for(p + "/schedule",
                                 [](const auto& j) { return j.value("task", "") == "T1"; }));
    monitor.publish(p + "/events", R"({"event":"succeeded","task":)" + std::string(100000, '[') +
                                       std::string(100000, ']') + "}");
    ASSERT_TRUE(monitor.wait_for(p + "/schedule", [](const auto& j) {
        return j.value("event", "") == "error" &&
               j.value("message", "").find("nested deeper") != std::string::npos;
    })) << "the bridge did not answer the deep event";
    monitor.publish(p + "/events", R"({"event":"succeeded","task":"T1"})");
    EXPECT_TRUE(monitor.wait_for(p + "/schedule",
                                 [](const auto& j) { return j.value("task", "") == "T2"; }));
    kill(bridge.pid, SIGTERM);
    EXPECT_EQ(bridge.wait_exit(), 0);
}

// Two cells of one job under two topic prefixes shared the default client id
// (hrcplan-JOB): one broker session holding both subscriptions, each bridge
// taking the other's connection over, and an event of cell 1 applied by cell 2.
// The default id is the prefix's; each cell takes only its own events.
TEST(Mqtt, TwoCellsOfOneJobUnderTwoPrefixesKeepTheirEventsApart) {
    Broker broker;
    const std::string p1 = "cellA" + std::to_string(broker.port),
                      p2 = "cellB" + std::to_string(broker.port);
    Client monitor(broker.port, "monitor-" + std::to_string(broker.port),
                   {p1 + "/schedule", p2 + "/schedule"});
    auto args = [&](const std::string& p) {
        return std::vector<std::string>{binary(),
                                        "run",
                                        source_path("models/casing-assembly.job"),
                                        "--mqtt",
                                        "127.0.0.1:" + std::to_string(broker.port),
                                        "--topic-prefix",
                                        p};
    };
    Child one(args(p1));
    ASSERT_TRUE(monitor.wait_for(p1 + "/schedule",
                                 [](const auto& j) { return j.value("task", "") == "T1"; }));
    Child two(args(p2));
    ASSERT_TRUE(monitor.wait_for(p2 + "/schedule",
                                 [](const auto& j) { return j.value("task", "") == "T1"; }));
    monitor.publish(p1 + "/events", R"({"event":"succeeded","task":"T1","id":"one-1"})");
    ASSERT_TRUE(monitor.wait_for(p1 + "/schedule", [](const auto& j) {
        return j.value("event", "") == "accepted" && j.value("id", "") == "one-1";
    })) << "cell 1 did not take its own event";
    ASSERT_TRUE(monitor.wait_for(p1 + "/schedule",
                                 [](const auto& j) { return j.value("task", "") == "T2"; }));
    // cell 2 takes its own event as its first: T1 is still running there
    monitor.publish(p2 + "/events", R"({"event":"succeeded","task":"T1","id":"two-1"})");
    ASSERT_TRUE(monitor.wait_for(p2 + "/schedule", [](const auto& j) {
        return j.value("event", "") == "accepted" && j.value("id", "") == "two-1";
    })) << "cell 2 did not take its own event (T1 was done there already?)";
    kill(one.pid, SIGTERM);
    kill(two.pid, SIGTERM);
    EXPECT_EQ(one.wait_exit(), 0);
    EXPECT_EQ(two.wait_exit(), 0);
    for (Child* c : {&one, &two})
        for (const auto& line : c->lines())
            EXPECT_EQ(line.find("took over"), std::string::npos) << line;
}

} // namespace
