// The MQTT bridge: `hrcplan run FILE --mqtt HOST:PORT [--topic-prefix P]`.
//
// The same driver as over standard input, with the broker as transport:
//   P/events          in   monitor events, one JSON object per message (QoS 1)
//   P/schedule        out  every output line, in order (QoS 1)
//   P/actor/NAME      out  each "start" line again, on its actor's own topic (QoS 1)
//   P/status          out  retained: online, finished; the will says offline
// Each output message is the line standard input would give, with "run" (this
// bridge process) and "seq" (1, 2, ...) added: QoS 1 may deliver a message
// twice, and a subscriber drops a (run, seq) it has seen.
//
// The session is persistent (clean session off, a fixed client id), the bridge
// subscribes again on every connect, and libmosquitto's network thread
// reconnects with a backoff, so a broker that restarts (with persistence on)
// loses nothing: its stored session still holds the events published meanwhile.
// QoS 1 is at least once; events with an "id" are applied once (driver.hpp).
// Every output line is also written to standard output, as a log.
#include "cli/commands.hpp"
#include "cli/driver.hpp"

#include <mosquitto.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <deque>
#include <iostream>
#include <mutex>
#include <ostream>
#include <thread>
#include <unistd.h>

namespace hrcplan::cli {

namespace {

std::atomic<bool> stop_requested{false};
extern "C" void on_stop_signal(int) {
    stop_requested = true;
}

struct Bridge {
    std::mutex m;
    std::condition_variable cv;
    std::deque<std::string> inbox;
    bool connected = false;
    std::size_t unacked = 0; ///< QoS 1 publishes without their PUBACK yet
    std::string events_topic;
    std::ostream* err = nullptr;
    mosquitto* mosq = nullptr;

    void publish(const std::string& topic, const std::string& payload, bool retain = false) {
        int mid = 0;
        {
            std::lock_guard lock(m);
            ++unacked;
        }
        int rc = mosquitto_publish(mosq, &mid, topic.c_str(), static_cast<int>(payload.size()),
                                   payload.data(), 1, retain);
        // MOSQ_ERR_NO_CONN: queued by libmosquitto, sent on reconnect
        if (rc != MOSQ_ERR_SUCCESS && rc != MOSQ_ERR_NO_CONN) {
            std::lock_guard lock(m);
            --unacked;
            *err << "hrcplan: cannot publish on " << topic << ": " << mosquitto_strerror(rc)
                 << "\n";
        }
    }
};

extern "C" void on_connect(mosquitto* mosq, void* self, int rc) {
    auto* b = static_cast<Bridge*>(self);
    if (rc != 0)
        return;
    mosquitto_subscribe(mosq, nullptr, b->events_topic.c_str(), 1);
    std::lock_guard lock(b->m);
    b->connected = true;
    b->cv.notify_all();
}

extern "C" void on_disconnect(mosquitto*, void* self, int) {
    auto* b = static_cast<Bridge*>(self);
    std::lock_guard lock(b->m);
    b->connected = false;
}

extern "C" void on_message(mosquitto*, void* self, const mosquitto_message* msg) {
    auto* b = static_cast<Bridge*>(self);
    std::string payload(static_cast<const char*>(msg->payload),
                        static_cast<std::size_t>(msg->payloadlen));
    std::lock_guard lock(b->m);
    b->inbox.push_back(std::move(payload));
    b->cv.notify_all();
}

extern "C" void on_publish(mosquitto*, void* self, int) {
    auto* b = static_cast<Bridge*>(self);
    std::lock_guard lock(b->m);
    if (b->unacked)
        --b->unacked;
    b->cv.notify_all();
}

extern "C" void on_wipe_connack(mosquitto*, void* acked, int) {
    *static_cast<bool*>(acked) = true;
}

// A fresh run must not inherit events a broker still holds for an earlier run's
// session: connecting once with a clean session wipes it. (--resume keeps it: the
// events published while the bridge was down are the ones to go on with.)
bool wipe_session(const std::string& host, int port, const std::string& id, double timeout,
                  std::ostream& err) {
    using namespace std::chrono;
    auto deadline = steady_clock::now() + duration<double>(timeout);
    bool acked = false;
    mosquitto* m = mosquitto_new(id.c_str(), true, &acked);
    if (!m)
        return false;
    mosquitto_connect_callback_set(m, on_wipe_connack);
    int rc = MOSQ_ERR_UNKNOWN;
    while (!stop_requested) {
        rc = mosquitto_connect(m, host.c_str(), port, 10);
        if (rc == MOSQ_ERR_SUCCESS || steady_clock::now() > deadline)
            break;
        std::this_thread::sleep_for(milliseconds(200));
    }
    if (rc == MOSQ_ERR_SUCCESS) {
        // wait for the CONNACK, so the broker has dropped the old session
        for (int i = 0; i < 250 && !acked && mosquitto_loop(m, 20, 1) == MOSQ_ERR_SUCCESS; ++i) {
        }
        mosquitto_disconnect(m);
        mosquitto_loop(m, 20, 1);
    } else {
        err << "hrcplan: no MQTT broker at " << host << ":" << port << " within " << timeout
            << " s\n";
    }
    mosquitto_destroy(m);
    return rc == MOSQ_ERR_SUCCESS;
}

struct LibInit {
    LibInit() { mosquitto_lib_init(); }
    ~LibInit() { mosquitto_lib_cleanup(); }
};

} // namespace

int run_mqtt(const DriverOptions& options, const MqttOptions& mo, std::ostream& out,
             std::ostream& err) {
    Bridge b;
    b.err = &err;
    // The driver's first lines come before the connection: held until it is up.
    std::vector<nlohmann::json> held;
    bool live = false;
    std::string prefix, schedule_topic, status_topic;
    // QoS 1 is at least once on the way out too: every message carries "seq",
    // 1, 2, ... from the bridge's start, so that a subscriber drops repeats
    // ("run" names the bridge process, so that "seq" starting again is no repeat)
    std::uint64_t seq = 0;
    const std::string run_id = [] {
        char buf[40];
        auto ns =
            std::chrono::system_clock::now().time_since_epoch() / std::chrono::microseconds(1);
        std::snprintf(buf, sizeof buf, "%llx-%x", static_cast<unsigned long long>(ns),
                      static_cast<unsigned>(getpid()));
        return std::string(buf);
    }();
    auto send = [&](nlohmann::json j) {
        j["run"] = run_id;
        j["seq"] = ++seq;
        std::string line = j.dump();
        b.publish(schedule_topic, line);
        if (j.value("event", "") == "start" || j.value("event", "") == "running")
            b.publish(prefix + "/actor/" + j.value("actor", ""), line);
    };
    auto sink = [&](const nlohmann::json& j) {
        out << j.dump() << "\n" << std::flush;
        if (live)
            send(j);
        else
            held.push_back(j);
    };
    Driver driver(sink);
    if (int rc = driver.open(options, err); rc != ok)
        return rc;
    const std::string job_name(driver.job().name());
    prefix = mo.prefix.empty() ? "hrcplan/" + job_name : mo.prefix;
    while (!prefix.empty() && prefix.back() == '/')
        prefix.pop_back();
    if (prefix.empty() || prefix.find_first_of("+#") != std::string::npos) {
        err << "hrcplan: --topic-prefix must be a topic without wildcards, not " << mo.prefix
            << "\n";
        return usage;
    }
    b.events_topic = prefix + "/events";
    schedule_topic = prefix + "/schedule";
    status_topic = prefix + "/status";
    const std::string client_id = mo.client_id.empty() ? "hrcplan-" + job_name : mo.client_id;

    LibInit lib;
    if (!options.resume && !wipe_session(mo.host, mo.port, client_id, mo.connect_timeout, err))
        return failed;
    b.mosq = mosquitto_new(client_id.c_str(), /*clean_session=*/false, &b);
    if (!b.mosq) {
        err << "hrcplan: cannot make an MQTT client\n";
        return failed;
    }
    struct Free {
        mosquitto* m;
        ~Free() { mosquitto_destroy(m); }
    } free_mosq{b.mosq};
    mosquitto_int_option(b.mosq, MOSQ_OPT_TCP_NODELAY, 1);
    // a window of in-flight QoS 1 messages: libmosquitto finds an acknowledged one
    // by a linear search, so an unbounded window costs O(n^2) under a burst
    mosquitto_max_inflight_messages_set(b.mosq, 64);
    mosquitto_reconnect_delay_set(b.mosq, 1, 4, true);
    const std::string offline = nlohmann::json{{"status", "offline"}, {"job", job_name}}.dump();
    mosquitto_will_set(b.mosq, status_topic.c_str(), static_cast<int>(offline.size()),
                       offline.data(), 1, true);
    mosquitto_connect_callback_set(b.mosq, on_connect);
    mosquitto_disconnect_callback_set(b.mosq, on_disconnect);
    mosquitto_message_callback_set(b.mosq, on_message);
    mosquitto_publish_callback_set(b.mosq, on_publish);

    if (int rc = mosquitto_connect_async(b.mosq, mo.host.c_str(), mo.port, 10);
        rc != MOSQ_ERR_SUCCESS && rc != MOSQ_ERR_ERRNO) {
        err << "hrcplan: cannot connect to " << mo.host << ":" << mo.port << ": "
            << mosquitto_strerror(rc) << "\n";
        return failed;
    }
    if (int rc = mosquitto_loop_start(b.mosq); rc != MOSQ_ERR_SUCCESS) {
        err << "hrcplan: cannot start the MQTT loop: " << mosquitto_strerror(rc) << "\n";
        return failed;
    }
    struct Stop {
        mosquitto* m;
        ~Stop() { mosquitto_loop_stop(m, true); }
    } stop_loop{b.mosq};

    auto old_int = std::signal(SIGINT, on_stop_signal);
    auto old_term = std::signal(SIGTERM, on_stop_signal);
    struct Restore {
        decltype(old_int) i, t;
        ~Restore() {
            std::signal(SIGINT, i);
            std::signal(SIGTERM, t);
            stop_requested = false;
        }
    } restore{old_int, old_term};

    using namespace std::chrono;
    {
        std::unique_lock lock(b.m);
        auto deadline = steady_clock::now() + duration<double>(mo.connect_timeout);
        while (!b.connected && !stop_requested)
            if (b.cv.wait_until(lock, deadline) == std::cv_status::timeout && !b.connected) {
                err << "hrcplan: no MQTT broker at " << mo.host << ":" << mo.port << " within "
                    << mo.connect_timeout << " s\n";
                return failed;
            }
    }
    err << "hrcplan: serving job " << job_name << " on " << mo.host << ":" << mo.port
        << ", events on " << b.events_topic << ", schedule on " << schedule_topic << "\n";
    b.publish(status_topic,
              nlohmann::json{{"status", "online"},
                             {"job", job_name},
                             {"run", run_id},
                             {"accepted", driver.accepted()}}
                  .dump(),
              true);
    live = true;
    for (const auto& j : held)
        send(j);
    held.clear();

    std::size_t number = 0;
    bool announced_end = false;
    int exit = ok;
    while (!stop_requested) {
        std::string payload;
        {
            std::unique_lock lock(b.m);
            b.cv.wait_for(lock, milliseconds(100), [&] { return !b.inbox.empty(); });
            if (b.inbox.empty()) {
                if (announced_end && b.unacked == 0)
                    break;
                continue;
            }
            payload = std::move(b.inbox.front());
            b.inbox.pop_front();
        }
        if (!driver.feed(payload, ++number)) {
            exit = usage; // the journal cannot be written
            break;
        }
        if (driver.finished() && !announced_end && !mo.stay) {
            b.publish(status_topic,
                      nlohmann::json{{"status", "finished"}, {"job", job_name}}.dump(), true);
            announced_end = true;
        }
    }
    // the end of the job, or a signal: the last publishes acknowledged (a few
    // seconds at most), then a clean disconnect, so no will is sent
    {
        std::unique_lock lock(b.m);
        b.cv.wait_for(lock, seconds(5), [&] { return b.unacked == 0; });
    }
    if (!announced_end)
        b.publish(status_topic, offline, true);
    {
        std::unique_lock lock(b.m);
        b.cv.wait_for(lock, seconds(2), [&] { return b.unacked == 0; });
    }
    mosquitto_disconnect(b.mosq);
    return exit;
}

} // namespace hrcplan::cli
