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

struct Message {
    std::string payload;
    bool retained = false; ///< a retained message, held by the broker for any subscriber
};

struct Bridge {
    std::mutex m;
    std::condition_variable cv;
    std::deque<Message> inbox;
    bool connected = false;
    std::size_t unacked = 0; ///< QoS 1 publishes without their PUBACK yet
    std::string events_topic, status_topic, run_id;
    std::string taken_over_by; ///< the run id of another bridge that said it is online here
    std::string displaced;     ///< the run this one took over from (--take-over): not another
    int connects = 0;          ///< connections so far: the status is said again on each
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
    // the status too: another bridge saying it is online here has taken over
    mosquitto_subscribe(mosq, nullptr, b->status_topic.c_str(), 1);
    std::lock_guard lock(b->m);
    b->connected = true;
    ++b->connects;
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
    if (b->status_topic == msg->topic) {
        auto j = nlohmann::json::parse(payload, nullptr, false);
        if (j.is_object() && j.value("status", "") == "online" && j.contains("run") &&
            j["run"].is_string() && j["run"].get<std::string>() != b->run_id &&
            j["run"].get<std::string>() != b->displaced)
            b->taken_over_by = j["run"].get<std::string>();
    } else if (b->events_topic == msg->topic) {
        b->inbox.push_back({std::move(payload), msg->retain});
    } // else a message for another topic the session holds (another bridge's, under
      // the same client id): not this cell's event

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

// Who serves the job now: the retained P/status as the broker holds it, read
// through a connection of its own (a client id of its own, clean session), so
// that asking does not take over a live bridge's session. A probe message
// published after both subscriptions comes back after any retained status.
struct Owner {
    std::string status_topic, probe_topic;
    int subacks = 0;
    bool echoed = false, connected = false, published = false;
    std::string status; ///< the retained status's payload, if any
};

extern "C" void on_owner_connect(mosquitto* m, void* self, int rc) {
    auto* o = static_cast<Owner*>(self);
    if (rc != 0)
        return;
    o->connected = true;
    mosquitto_subscribe(m, nullptr, o->status_topic.c_str(), 1);
    mosquitto_subscribe(m, nullptr, o->probe_topic.c_str(), 1);
}

extern "C" void on_owner_subscribe(mosquitto* m, void* self, int, int, const int*) {
    auto* o = static_cast<Owner*>(self);
    if (++o->subacks == 2)
        mosquitto_publish(m, nullptr, o->probe_topic.c_str(), 1, "?", 1, false);
}

extern "C" void on_owner_publish(mosquitto*, void* self, int) {
    static_cast<Owner*>(self)->published = true;
}

extern "C" void on_owner_message(mosquitto*, void* self, const mosquitto_message* msg) {
    auto* o = static_cast<Owner*>(self);
    if (o->status_topic == msg->topic)
        o->status.assign(static_cast<const char*>(msg->payload),
                         static_cast<std::size_t>(msg->payloadlen));
    else if (o->probe_topic == msg->topic)
        o->echoed = true;
}

// The run id of another bridge whose status on the broker is "online", or
// empty; nullopt when the broker did not answer in time.
std::optional<std::string> online_owner(const std::string& host, int port, const std::string& id,
                                        const std::string& status_topic,
                                        const std::string& probe_topic, double timeout,
                                        const std::string* take_over_status, std::ostream& err) {
    using namespace std::chrono;
    auto deadline = steady_clock::now() + duration<double>(timeout);
    Owner o;
    o.status_topic = status_topic;
    o.probe_topic = probe_topic;
    mosquitto* m = mosquitto_new(id.c_str(), true, &o);
    if (!m)
        return std::nullopt;
    mosquitto_connect_callback_set(m, on_owner_connect);
    mosquitto_subscribe_callback_set(m, on_owner_subscribe);
    mosquitto_message_callback_set(m, on_owner_message);
    mosquitto_publish_callback_set(m, on_owner_publish);
    int rc = MOSQ_ERR_UNKNOWN;
    while (!stop_requested) {
        rc = mosquitto_connect(m, host.c_str(), port, 10);
        if (rc == MOSQ_ERR_SUCCESS || steady_clock::now() > deadline)
            break;
        std::this_thread::sleep_for(milliseconds(200));
    }
    if (rc == MOSQ_ERR_SUCCESS) {
        while (!o.echoed && !stop_requested && steady_clock::now() < deadline &&
               mosquitto_loop(m, 50, 1) == MOSQ_ERR_SUCCESS) {
        }
        auto j = nlohmann::json::parse(o.status, nullptr, false);
        if (o.echoed && take_over_status && j.is_object() && j.value("status", "") == "online") {
            // --take-over: this bridge's status first, on this connection of its own, so
            // that the live bridge hears it and stops before the shared client id is used
            o.published = false;
            mosquitto_publish(m, nullptr, status_topic.c_str(),
                              static_cast<int>(take_over_status->size()), take_over_status->data(),
                              1, true);
            while (!o.published && steady_clock::now() < deadline &&
                   mosquitto_loop(m, 50, 1) == MOSQ_ERR_SUCCESS) {
            }
        }
        mosquitto_disconnect(m);
        mosquitto_loop(m, 20, 1);
    }
    mosquitto_destroy(m);
    if (!o.echoed) {
        err << "hrcplan: no MQTT broker at " << host << ":" << port << " within " << timeout
            << " s\n";
        return std::nullopt;
    }
    auto j = nlohmann::json::parse(o.status, nullptr, false);
    if (j.is_object() && j.value("status", "") == "online" && j.contains("run") &&
        j["run"].is_string())
        return j["run"].get<std::string>();
    return std::string();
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
    // held, on standard output too, until the bridge serves: a bridge refused
    // (another one serves the job, a bad prefix, no broker) writes no lines
    auto sink = [&](const nlohmann::json& j) {
        if (live) {
            out << j.dump() << "\n" << std::flush;
            send(j);
        } else {
            held.push_back(j);
        }
    };
    Driver driver(sink);
    if (int rc = driver.open(options, err); rc != ok)
        return rc;
    const std::string job_name(driver.job().name());
    prefix = mo.prefix.empty() ? "hrcplan/" + job_name : mo.prefix;
    while (!prefix.empty() && prefix.back() == '/')
        prefix.pop_back();
    if (prefix.empty() || prefix.find_first_of("+#") != std::string::npos || prefix[0] == '$') {
        std::string used = mo.prefix.empty() ? "hrcplan/" + job_name : mo.prefix;
        if (used.size() > 60)
            used = used.substr(0, 60) + "...";
        err << "hrcplan: --topic-prefix must be a topic without wildcards, not beginning "
               "with $ (brokers keep those), not "
            << nlohmann::json(used).dump(-1, ' ', true, nlohmann::json::error_handler_t::replace)
            << (mo.prefix.empty() ? " (made of the job's name: give --topic-prefix)" : "") << "\n";
        return usage;
    }
    b.events_topic = prefix + "/events";
    schedule_topic = prefix + "/schedule";
    status_topic = prefix + "/status";
    b.status_topic = status_topic;
    b.run_id = run_id;
    // every topic the bridge uses must be one a broker takes: a bridge that says
    // "serving" while it subscribed to nothing would wait for ever
    {
        std::vector<std::string> topics{b.events_topic, schedule_topic, status_topic};
        for (ActorId a = 0; a < driver.job().actor_count(); ++a)
            topics.push_back(prefix + "/actor/" + driver.job().actor(a).name);
        std::string shown = mo.prefix.size() > 60 ? mo.prefix.substr(0, 60) + "..." : mo.prefix;
        for (const auto& t : topics) {
            std::string why;
            if (t.size() > 65535)
                why = "makes a topic of " + std::to_string(t.size()) +
                      " bytes, and MQTT's topics have at most 65535";
            else if (t.find('\0') != std::string::npos ||
                     mosquitto_validate_utf8(t.data(), static_cast<int>(t.size())) !=
                         MOSQ_ERR_SUCCESS)
                why = "is not valid UTF-8 (or holds a control character MQTT refuses)";
            else if (mosquitto_pub_topic_check2(t.data(), t.size()) != MOSQ_ERR_SUCCESS)
                why = "makes an invalid topic";
            if (!why.empty()) {
                err << "hrcplan: --topic-prefix " << why << ": "
                    << nlohmann::json(shown).dump(-1, ' ', true,
                                                  nlohmann::json::error_handler_t::replace)
                    << "\n";
                return usage;
            }
        }
    }
    // the default client id is the topic prefix's: two cells of one job under two
    // prefixes must not share a broker session (each would take the other's
    // connection over, and the session holds both cells' subscriptions)
    const std::string client_id = mo.client_id.empty() ? "hrcplan:" + prefix : mo.client_id;
    {
        std::string why;
        if (client_id.empty() || (mo.client_id_given && mo.client_id.empty()))
            why = "is empty";
        else if (client_id.size() + 60 > 65535) // with the owner probe's "-owner-RUN"
            why = "has " + std::to_string(client_id.size()) +
                  " bytes, and MQTT's client ids (with the probe's suffix) have at most 65535";
        else if (client_id.find('\0') != std::string::npos ||
                 mosquitto_validate_utf8(client_id.data(), static_cast<int>(client_id.size())) !=
                     MOSQ_ERR_SUCCESS)
            why = "is not valid UTF-8 (or holds a control character MQTT refuses)";
        // the will (`offline`, with the job's name) is a string of MQTT's too
        const std::size_t will = nlohmann::json{{"status", "offline"}, {"job", job_name}}
                                     .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)
                                     .size();
        if (why.empty() && will > 65535) {
            err << "hrcplan: the job's name makes a status message of " << will
                << " bytes, and MQTT's will messages have at most 65535: name the job shorter\n";
            return usage;
        }
        if (!why.empty()) {
            const std::string& named = mo.client_id_given ? mo.client_id : client_id;
            std::string shown = named.size() > 60 ? named.substr(0, 60) + "..." : named;
            err << "hrcplan: the MQTT client id "
                << (mo.client_id_given ? "(--client-id) " : "(hrcplan: and the topic prefix) ")
                << why << ": "
                << nlohmann::json(shown).dump(-1, ' ', true,
                                              nlohmann::json::error_handler_t::replace)
                << "\n";
            return usage;
        }
    }

    LibInit lib;
    // one bridge a job: a second one on the same topics would split its events
    // (and, with the same client id, each connection would take the other's over)
    {
        const std::string online = nlohmann::json{
            {"status", "online"},
            {"job", job_name},
            {"run", run_id},
            {"accepted",
             driver.accepted()}}.dump();
        auto owner = online_owner(mo.host, mo.port, client_id + "-owner-" + run_id, status_topic,
                                  prefix + "/owner/" + run_id, mo.connect_timeout,
                                  mo.take_over ? &online : nullptr, err);
        if (!owner)
            return usage; // no broker: an input that cannot be read
        if (!owner->empty()) {
            if (!mo.take_over) {
                err << "hrcplan: another bridge (run " << *owner << ") serves " << prefix
                    << ": its " << status_topic
                    << " says online; stop it first, or --take-over if it is gone\n";
                return usage;
            }
            err << "hrcplan: taking over " << prefix << " from the bridge of run " << *owner
                << " (--take-over)\n";
            b.displaced = *owner;
        }
    }
    if (!options.resume && !wipe_session(mo.host, mo.port, client_id, mo.connect_timeout, err))
        return usage; // no broker: an input that cannot be read
    b.mosq = mosquitto_new(client_id.c_str(), /*clean_session=*/false, &b);
    if (!b.mosq) {
        err << "hrcplan: cannot make an MQTT client\n";
        return usage; // no broker: an input that cannot be read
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
        return usage; // no broker: an input that cannot be read
    }
    if (int rc = mosquitto_loop_start(b.mosq); rc != MOSQ_ERR_SUCCESS) {
        err << "hrcplan: cannot start the MQTT loop: " << mosquitto_strerror(rc) << "\n";
        return usage; // no broker: an input that cannot be read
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
                return usage; // no broker: an input that cannot be read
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
    for (const auto& j : held) {
        out << j.dump() << "\n";
        send(j);
    }
    out << std::flush;
    held.clear();

    std::size_t number = 0;
    bool announced_end = false;
    int connects_seen = 1;
    int exit = ok;
    std::string taken_over_by;
    while (!stop_requested) {
        std::string payload;
        bool retained = false;
        {
            std::unique_lock lock(b.m);
            b.cv.wait_for(lock, milliseconds(100),
                          [&] { return !b.inbox.empty() || !b.taken_over_by.empty(); });
            if (!b.taken_over_by.empty()) {
                taken_over_by = b.taken_over_by;
                break;
            }
            if (b.connects > connects_seen && !announced_end) {
                // connected again: the status says online again (a will of a lost
                // connection may have said offline meanwhile)
                connects_seen = b.connects;
                lock.unlock();
                b.publish(status_topic,
                          nlohmann::json{{"status", "online"},
                                         {"job", job_name},
                                         {"run", run_id},
                                         {"accepted", driver.accepted()}}
                              .dump(),
                          true);
                continue;
            }
            if (b.inbox.empty()) {
                if (announced_end && b.unacked == 0)
                    break;
                continue;
            }
            payload = std::move(b.inbox.front().payload);
            retained = b.inbox.front().retained;
            b.inbox.pop_front();
        }
        if (retained) {
            // a retained message is held by the broker for every new subscriber: not an
            // event that happened in this run (a fresh bridge would apply it at start)
            sink({{"event", "error"},
                  {"line", ++number},
                  {"message", "a retained message on " + b.events_topic +
                                  " is not applied: events are published without retain"}});
            continue;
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
    if (!taken_over_by.empty()) {
        // visible in the output (and so on P/schedule) and on standard error
        sink({{"event", "error"},
              {"message",
               "another bridge (run " + taken_over_by + ") took over " + prefix + ": stopping"}});
        err << "hrcplan: another bridge (run " << taken_over_by << ") took over " << prefix
            << ": stopping\n";
        exit = usage;
        announced_end = true; // its status stands: no "offline" over it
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
