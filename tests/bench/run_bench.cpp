// hrcplan run as a cell links it: events per second and the latency from a
// monitor event to the last line it causes (the assignments), over standard
// input and through the MQTT bridge on loopback, on the casing job and on a
// generated 10,000-task job (the scheduler bench's stations).
//
// References in the same run: the pure core alone (observe + schedule), and the
// driver in-process (JSON in, JSON out, no process); for MQTT, a bare round trip
// through the same broker (publish, receive it back). Figures are counters:
// events_per_second, median_us, p99_us, and ratios against the reference.
#include "cli/driver.hpp"
#include "loopback.hpp"

#include <hrcplan/parse.hpp>
#include <hrcplan/scheduler.hpp>

#include <benchmark/benchmark.h>
#include <mosquitto.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <queue>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace {

using namespace hrcplan;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

std::string stations(int tasks) {
    std::string s = "job \"stations\"\nactor H human levels 1..2\nactor R robot optional\n";
    s += "task S0 \"Start\" by H\n";
    int n = tasks / 4;
    for (int k = 1; k <= n; ++k) {
        std::string p = "S" + std::to_string(k - 1), i = std::to_string(k);
        s += "task N" + i + " \"novice " + i + "\" by H after " + p + " duration 4\n";
        s += "task E" + i + " \"expert " + i + "\" by H after " + p + " level 2 duration 3\n";
        s += "task R" + i + " \"robot " + i + "\" by R after " + p + " duration 2 uses cell" + i +
             "\n";
        s += "task S" + i + " \"check " + i + "\" by any human after R" + i + " | N" + i + " | E" +
             i + (k == n ? " final" : "") + "\n";
    }
    return s;
}

// A job file and its complete event stream (each running task reports in the
// order of its end time), with ids, and the lines each event causes.
struct Workload {
    std::string path;
    std::optional<Job> job;
    std::vector<std::string> events;
    std::vector<std::size_t> lines_per_event; ///< from the in-process driver
    std::size_t first_lines = 0;              ///< before any event
};

Workload make_workload(const std::string& name) {
    Workload w;
    if (name == "casing") {
        w.path = std::string(HRCPLAN_SOURCE_DIR) + "/models/casing-assembly.job";
        std::ifstream in(w.path);
        std::stringstream s;
        s << in.rdbuf();
        w.job = *parse_job(s.str()).job;
    } else {
        w.path = (fs::temp_directory_path() /
                  ("hrcplan-bench-stations-" + std::to_string(getpid()) + ".job"))
                     .string();
        std::string text = stations(10000);
        std::ofstream(w.path) << text;
        w.job = *parse_job(text).job;
    }
    const Job& job = *w.job;
    State s = start(job, full_scenario(job)).value();
    using Item = std::tuple<double, std::uint64_t, NodeId>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> running;
    std::uint64_t seq = 0;
    double now = 0;
    for (;;) {
        Scheduled sched = schedule(s);
        s = std::move(sched.state);
        for (const Assignment& a : sched.assignments)
            running.emplace(now + job.duration(origin(s, a.task)), seq++, a.task);
        if (finished(s) || running.empty())
            break;
        auto [t, q, x] = running.top();
        running.pop();
        now = t;
        std::string task(node_name(s, x));
        s = observe(s, Succeeded{task}).value();
        w.events.push_back(
            nlohmann::json{{"event", "succeeded"}, {"task", task}, {"id", w.events.size() + 1}}
                .dump());
    }
    // what the driver writes for each
    std::size_t count = 0;
    cli::Driver d([&](const nlohmann::json&) { ++count; });
    cli::DriverOptions o;
    o.file = w.path;
    std::ostringstream err;
    if (d.open(o, err) != 0)
        throw std::runtime_error(err.str());
    w.first_lines = count;
    for (std::size_t i = 0; i < w.events.size(); ++i) {
        count = 0;
        d.feed(w.events[i], i + 1);
        w.lines_per_event.push_back(count);
    }
    if (!d.finished())
        throw std::runtime_error("the workload does not finish the job");
    return w;
}

const Workload& workload(const std::string& name) {
    static std::map<std::string, Workload> cache;
    auto it = cache.find(name);
    if (it == cache.end())
        it = cache.emplace(name, make_workload(name)).first;
    return it->second;
}

const std::string kinds[] = {"casing", "stations-10000"};

double percentile(std::vector<double> v, double p) {
    if (v.empty())
        return 0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

double us(Clock::duration d) {
    return std::chrono::duration<double, std::micro>(d).count();
}

// --------------------------------------------------------- references

// the pure core on the same stream: observe + schedule per event
double core_events_per_second(const Workload& w, int rounds) {
    const Job& job = *w.job;
    std::vector<Event> events;
    for (const auto& l : w.events)
        events.push_back(Succeeded{nlohmann::json::parse(l)["task"].get<std::string>()});
    auto t0 = Clock::now();
    for (int r = 0; r < rounds; ++r) {
        State s = schedule(start(job, full_scenario(job)).value()).state;
        for (const Event& e : events)
            s = schedule(observe(s, e).value()).state;
        benchmark::DoNotOptimize(s);
    }
    return static_cast<double>(events.size()) * rounds /
           std::chrono::duration<double>(Clock::now() - t0).count();
}

void BM_Core(benchmark::State& state) {
    const Workload& w = workload(kinds[state.range(0)]);
    double eps = 0;
    for (auto _ : state)
        eps = core_events_per_second(w, state.range(0) == 0 ? 20000 : 1);
    state.counters["events"] = static_cast<double>(w.events.size());
    state.counters["events_per_second"] = eps;
    state.SetLabel(kinds[state.range(0)]);
}

void BM_DriverInProcess(benchmark::State& state) {
    const Workload& w = workload(kinds[state.range(0)]);
    int rounds = state.range(0) == 0 ? 5000 : 1;
    double eps = 0, core = 0;
    for (auto _ : state) {
        double seconds = 0;
        for (int r = 0; r < rounds; ++r) {
            std::size_t bytes = 0;
            cli::Driver d([&](const nlohmann::json& j) { bytes += j.dump().size(); });
            cli::DriverOptions o;
            o.file = w.path;
            std::ostringstream err;
            d.open(o, err); // loading the job is not timed
            auto t0 = Clock::now();
            for (std::size_t i = 0; i < w.events.size(); ++i)
                d.feed(w.events[i], i + 1);
            seconds += std::chrono::duration<double>(Clock::now() - t0).count();
            benchmark::DoNotOptimize(bytes);
        }
        eps = static_cast<double>(w.events.size()) * rounds / seconds;
        core = core_events_per_second(w, state.range(0) == 0 ? 20000 : 1);
    }
    state.counters["events_per_second"] = eps;
    state.counters["core_over_driver"] = core / eps;
    state.SetLabel(kinds[state.range(0)] + ": parse, observe, schedule, report, serialise");
}

// ------------------------------------------------------ over stdin

struct Process {
    pid_t pid = -1;
    int in = -1, out = -1;
    std::string buf;
    Process(const std::vector<std::string>& args, bool pipe_out) {
        int a[2], b[2];
        if (pipe(a) != 0 || pipe(b) != 0)
            throw std::runtime_error("pipe");
        pid = fork();
        if (pid == 0) {
            dup2(a[0], 0);
            if (pipe_out)
                dup2(b[1], 1);
            else
                freopen("/dev/null", "w", stdout);
            freopen("/dev/null", "w", stderr);
            close(a[1]);
            close(b[0]);
            std::vector<char*> argv;
            for (const auto& s : args)
                argv.push_back(const_cast<char*>(s.c_str()));
            argv.push_back(nullptr);
            execv(argv[0], argv.data());
            _exit(127);
        }
        close(a[0]);
        close(b[1]);
        in = a[1];
        out = b[0];
    }
    void write_all(const std::string& s) {
        const char* p = s.data();
        std::size_t left = s.size();
        while (left) {
            ssize_t n = ::write(in, p, left);
            if (n <= 0)
                throw std::runtime_error("write");
            p += n;
            left -= static_cast<std::size_t>(n);
        }
    }
    // reads until `lines` more newlines have arrived
    void read_lines(std::size_t lines) {
        char tmp[65536];
        while (lines) {
            auto nl = buf.find('\n');
            if (nl != std::string::npos) {
                buf.erase(0, nl + 1);
                --lines;
                continue;
            }
            ssize_t n = ::read(out, tmp, sizeof tmp);
            if (n <= 0)
                throw std::runtime_error("hrcplan run ended early");
            buf.append(tmp, static_cast<std::size_t>(n));
        }
    }
    void close_in() {
        if (in >= 0)
            close(in);
        in = -1;
    }
    ~Process() {
        close_in();
        if (out >= 0)
            close(out);
        kill(pid, SIGTERM);
        waitpid(pid, nullptr, 0);
    }
};

// everything written at once (a pipelined monitor), every line read back
void BM_StdinThroughput(benchmark::State& state) {
    const Workload& w = workload(kinds[state.range(0)]);
    int rounds = state.range(0) == 0 ? 200 : 1;
    std::string all;
    for (const auto& e : w.events)
        all += e + "\n";
    std::size_t total = w.first_lines;
    for (auto n : w.lines_per_event)
        total += n;
    double eps = 0, startup_us = 0;
    for (auto _ : state) {
        double seconds = 0, start_total = 0;
        for (int r = 0; r < rounds; ++r) {
            auto t0 = Clock::now();
            Process p({HRCPLAN_BINARY, "run", w.path}, true);
            p.read_lines(w.first_lines); // the process is up and the job loaded
            auto t1 = Clock::now();
            std::thread writer([&] {
                p.write_all(all);
                p.close_in();
            });
            p.read_lines(total - w.first_lines);
            auto t2 = Clock::now();
            writer.join();
            seconds += std::chrono::duration<double>(t2 - t1).count();
            start_total += us(t1 - t0);
        }
        eps = static_cast<double>(w.events.size()) * rounds / seconds;
        startup_us = start_total / rounds;
    }
    double core = core_events_per_second(w, state.range(0) == 0 ? 20000 : 1);
    state.counters["events_per_second"] = eps;
    state.counters["core_over_stdin"] = core / eps;
    state.counters["startup_us"] = startup_us;
    state.SetLabel(kinds[state.range(0)] + ": " + std::to_string(w.events.size()) +
                   " events a run, " + std::to_string(rounds) + " runs");
}

// one event at a time: from writing it to reading the last line it causes
void BM_StdinLatency(benchmark::State& state) {
    const Workload& w = workload(kinds[state.range(0)]);
    int rounds = state.range(0) == 0 ? 100 : 1;
    std::vector<double> lat;
    for (auto _ : state) {
        for (int r = 0; r < rounds; ++r) {
            Process p({HRCPLAN_BINARY, "run", w.path}, true);
            p.read_lines(w.first_lines);
            for (std::size_t i = 0; i < w.events.size(); ++i) {
                auto t0 = Clock::now();
                p.write_all(w.events[i] + "\n");
                p.read_lines(w.lines_per_event[i]);
                lat.push_back(us(Clock::now() - t0));
            }
        }
    }
    state.counters["samples"] = static_cast<double>(lat.size());
    state.counters["median_us"] = percentile(lat, 0.5);
    state.counters["p99_us"] = percentile(lat, 0.99);
    state.SetLabel(kinds[state.range(0)]);
}

// ------------------------------------------------------ over MQTT

struct Broker {
    int port = hrcplan::testing::free_port();
    fs::path dir = fs::temp_directory_path() / ("hrcplan-bench-mqtt-" + std::to_string(getpid()));
    pid_t pid = -1;
    Broker() {
        fs::create_directories(dir);
        std::ofstream(dir / "m.conf")
            << "listener " << port << " 127.0.0.1\nallow_anonymous true\n"
            << "set_tcp_nodelay true\nmax_inflight_messages 0\nmax_queued_messages 0\n";
        pid = fork();
        if (pid == 0) {
            freopen("/dev/null", "w", stderr);
            execlp("mosquitto", "mosquitto", "-c", (dir / "m.conf").c_str(),
                   static_cast<char*>(nullptr));
            _exit(127);
        }
        for (int i = 0; i < 200 && !hrcplan::testing::port_open(port); ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    ~Broker() {
        kill(pid, SIGTERM);
        waitpid(pid, nullptr, 0);
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
};

struct Client {
    mosquitto* m;
    std::mutex mu;
    std::condition_variable cv;
    std::size_t received = 0;
    bool connected = false;
    std::string sub;
    Client(int port, std::string topic) : sub(std::move(topic)) {
        mosquitto_lib_init();
        m = mosquitto_new(nullptr, true, this);
        mosquitto_int_option(m, MOSQ_OPT_TCP_NODELAY, 1);
        mosquitto_max_inflight_messages_set(m, 0);
        mosquitto_connect_callback_set(m, [](mosquitto* mq, void* self, int) {
            auto* c = static_cast<Client*>(self);
            mosquitto_subscribe(mq, nullptr, c->sub.c_str(), 1);
        });
        mosquitto_subscribe_callback_set(m, [](mosquitto*, void* self, int, int, const int*) {
            auto* c = static_cast<Client*>(self);
            std::lock_guard l(c->mu);
            c->connected = true;
            c->cv.notify_all();
        });
        mosquitto_message_callback_set(m, [](mosquitto*, void* self, const mosquitto_message*) {
            auto* c = static_cast<Client*>(self);
            std::lock_guard l(c->mu);
            ++c->received;
            c->cv.notify_all();
        });
        mosquitto_connect(m, "127.0.0.1", port, 30);
        mosquitto_loop_start(m);
        std::unique_lock l(mu);
        cv.wait_for(l, std::chrono::seconds(10), [&] { return connected; });
    }
    bool wait_received(std::size_t n) {
        std::unique_lock l(mu);
        return cv.wait_for(l, std::chrono::seconds(60), [&] { return received >= n; });
    }
    void publish(const std::string& topic, const std::string& payload) {
        mosquitto_publish(m, nullptr, topic.c_str(), static_cast<int>(payload.size()),
                          payload.data(), 1, false);
    }
    ~Client() {
        mosquitto_disconnect(m);
        mosquitto_loop_stop(m, true);
        mosquitto_destroy(m);
    }
};

// mode 0: one event at a time, latency; mode 1: all at once, throughput
void mqtt_run(benchmark::State& state, int mode) {
    const Workload& w = workload(kinds[state.range(0)]);
    Broker broker;
    const std::string prefix = "bench/" + std::to_string(broker.port);
    std::vector<double> lat, echo;
    double eps = 0;
    for (auto _ : state) {
        Client c(broker.port, prefix + "/schedule");
        if (!c.connected) {
            state.SkipWithError("no broker (is mosquitto installed? tools/setup.sh)");
            return;
        }
        Process bridge({HRCPLAN_BINARY, "run", w.path, "--mqtt",
                        "127.0.0.1:" + std::to_string(broker.port), "--topic-prefix", prefix},
                       false);
        if (!c.wait_received(w.first_lines)) {
            state.SkipWithError("the bridge did not come up");
            return;
        }
        std::size_t expected = w.first_lines;
        auto t0 = Clock::now();
        if (mode == 0) {
            for (std::size_t i = 0; i < w.events.size(); ++i) {
                expected += w.lines_per_event[i];
                auto a = Clock::now();
                c.publish(prefix + "/events", w.events[i]);
                c.wait_received(expected);
                lat.push_back(us(Clock::now() - a));
            }
        } else {
            for (std::size_t i = 0; i < w.events.size(); ++i) {
                expected += w.lines_per_event[i];
                c.publish(prefix + "/events", w.events[i]);
            }
            c.wait_received(expected);
        }
        eps = static_cast<double>(w.events.size()) /
              std::chrono::duration<double>(Clock::now() - t0).count();
        // the reference: a bare round trip through the same broker
        Client e(broker.port, prefix + "/echo");
        for (int i = 0; i < 1000; ++i) {
            auto a = Clock::now();
            e.publish(prefix + "/echo", w.events[static_cast<std::size_t>(i) % w.events.size()]);
            e.wait_received(static_cast<std::size_t>(i) + 1);
            echo.push_back(us(Clock::now() - a));
        }
    }
    state.counters["events_per_second"] = eps;
    if (mode == 0) {
        state.counters["samples"] = static_cast<double>(lat.size());
        state.counters["median_us"] = percentile(lat, 0.5);
        state.counters["p99_us"] = percentile(lat, 0.99);
        state.counters["echo_median_us"] = percentile(echo, 0.5);
        state.counters["echo_p99_us"] = percentile(echo, 0.99);
        state.counters["median_over_echo"] = percentile(lat, 0.5) / percentile(echo, 0.5);
    }
    state.SetLabel(kinds[state.range(0)]);
}

void BM_MqttLatency(benchmark::State& state) {
    mqtt_run(state, 0);
}
void BM_MqttThroughput(benchmark::State& state) {
    mqtt_run(state, 1);
}

} // namespace

BENCHMARK(BM_Core)->DenseRange(0, 1)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DriverInProcess)->DenseRange(0, 1)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StdinThroughput)->DenseRange(0, 1)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StdinLatency)->DenseRange(0, 1)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MqttLatency)->DenseRange(0, 1)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MqttThroughput)->DenseRange(0, 1)->Iterations(1)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
