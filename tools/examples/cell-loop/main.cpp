// Embedding hrcplan::core in a cell controller's own event loop.
//
// The controller owns the loop and the I/O; hrcplan owns the decisions. Each
// monitor event is applied with observe(), which returns a new immutable state
// (or an error, and the old state is still the current one); schedule() then
// says which tasks to start on which actors. Here a simulated monitor reports
// each running task after its duration, and the robot's first attempt at T4
// fails, so the job recovers on the way. A running task the scheduler abandons
// (another path made it useless: Effects::abandoned) is stopped, and its pending
// report is dropped.
//
//   cmake -S tools/examples/cell-loop -B build-example -DCMAKE_PREFIX_PATH=<hrcplan's prefix>
//   cmake --build build-example && build-example/cell-loop models/casing-assembly.job
#include <hrcplan/parse.hpp>
#include <hrcplan/scheduler.hpp>

#include <fstream>
#include <iostream>
#include <map>
#include <queue>
#include <sstream>
#include <string>
#include <variant>

int main(int argc, char** argv) {
    if (argc < 2) {
        std::cerr << "usage: cell-loop JOB\n";
        return 2;
    }
    std::ifstream in(argv[1]);
    std::stringstream text;
    text << in.rdbuf();
    auto parsed = hrcplan::parse_job(text.str());
    if (!parsed.job) {
        std::cerr << hrcplan::render(parsed.diagnostics, argv[1], text.str());
        return 1;
    }
    const hrcplan::Job& job = *parsed.job;
    auto started = hrcplan::start(job, hrcplan::full_scenario(job));
    if (!started.ok()) {
        std::cerr << started.error().message << "\n";
        return 1;
    }
    // the controller's own event queue: (time, event, attempt), earliest first
    struct Timed {
        double time;
        hrcplan::Event event;
        int attempt;
    };
    auto later = [](const Timed& a, const Timed& b) { return a.time > b.time; };
    std::priority_queue<Timed, std::vector<Timed>, decltype(later)> queue(later);
    std::map<std::string, int> attempts, current_attempt;
    double now = 0;
    // the cell stops an abandoned task: its report, still queued, is stale
    auto stop = [&](const hrcplan::State& s, const hrcplan::Effects& effects) {
        for (const auto& ab : effects.abandoned) {
            std::string task(hrcplan::node_name(s, ab.task));
            std::cout << now << ": stop " << task << " on " << job.actor(ab.actor).name << " (abandoned)\n";
            ++current_attempt[task];
        }
    };
    auto dispatch = [&](const hrcplan::Scheduled& s) {
        for (const auto& a : s.assignments) {
            std::string task(hrcplan::node_name(s.state, a.task));
            std::cout << now << ": start " << task << " on " << job.actor(a.actor).name << "\n";
            double done = now + job.duration(hrcplan::origin(s.state, a.task));
            int attempt = ++current_attempt[task];
            if (task == "T4" && attempts[task]++ == 0)
                queue.push({done, hrcplan::Failed{task, hrcplan::FailureKind::restorable}, attempt});
            else
                queue.push({done, hrcplan::Succeeded{task}, attempt});
        }
        stop(s.state, s.effects);
    };
    hrcplan::Scheduled current = hrcplan::schedule(started.value());
    dispatch(current);
    int rejected = 0;
    while (!queue.empty() && !hrcplan::finished(current.state)) {
        auto [time, event, attempt] = queue.top();
        queue.pop();
        std::string task = std::visit(
            [](const auto& e) -> std::string {
                if constexpr (requires { e.task; })
                    return e.task;
                else
                    return "";
            },
            event);
        if (!task.empty() && attempt != current_attempt[task])
            continue; // the report of an attempt the cell stopped
        now = time;
        auto next = hrcplan::observe_effects(current.state, event);
        if (!next.ok()) { // the state is unchanged: log and go on
            std::cerr << "rejected " << hrcplan::describe(event) << ": " << next.error().message << "\n";
            ++rejected;
            continue;
        }
        std::cout << now << ": " << hrcplan::describe(event) << "\n";
        stop(next.value().state, next.value().effects);
        current = hrcplan::schedule(next.value().state);
        dispatch(current);
    }
    // a late duplicate report is an error value, never a corrupt state
    auto dup = hrcplan::observe(current.state, hrcplan::Succeeded{"T1"});
    std::cout << "duplicate report rejected: " << (dup.ok() ? "no" : "yes") << "\n";
    if (hrcplan::finished(current.state)) {
        std::cout << "finished at " << now << "\n";
        return rejected == 0 && !dup.ok() ? 0 : 1;
    }
    std::cout << "blocked: " << hrcplan::blocked(current.state).value_or("?") << "\n";
    return 1;
}
