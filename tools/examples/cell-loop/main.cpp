// Embedding hrcplan::runtime in a cell controller's own event loop.
//
// The controller owns the loop and the I/O; hrcplan owns the decisions and the
// journal. Each monitor event goes to Cell::apply(), which writes it to the
// journal (fsynced) before it returns what to act on: tasks to start, running
// tasks to stop (abandoned: another path made them useless), recoveries, the end
// of the job. An event that does not fit is an error value and changes nothing.
// Here a simulated monitor reports each running task after its duration, and the
// robot's first attempt at T4 fails, so the job recovers on the way. Every
// report carries an id (`e1`, `e2`, ...): a report delivered twice is
// acknowledged once.
//
// With --journal PATH the run is crash-safe: --stop-after N ends the process
// abruptly after N events (as a crash would: no destructor runs), and
// --journal PATH --resume goes on from where the journal stops, with the tasks
// that were running still running. The monitor then sends its last report again
// (at least once): the cell says it is a duplicate.
//
//   cmake -S tools/examples/cell-loop -B build-example -DCMAKE_PREFIX_PATH=<hrcplan's prefix>
//   cmake --build build-example
//   build-example/cell-loop models/casing-assembly.job --journal run.journal --stop-after 5
//   build-example/cell-loop models/casing-assembly.job --journal run.journal --resume
#include <hrcplan/parse.hpp>
#include <hrcplan/runtime/cell.hpp>
#include <hrcplan/runtime/digest.hpp>

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <queue>
#include <sstream>
#include <string>
#include <variant>

namespace rt = hrcplan::runtime;

namespace {

struct Args {
    std::string job, journal;
    bool resume = false;
    long stop_after = -1;
};

bool parse_args(int argc, char** argv, Args& a) {
    for (int i = 1; i < argc; ++i) {
        std::string arg = argv[i];
        if (arg == "--journal" && i + 1 < argc)
            a.journal = argv[++i];
        else if (arg == "--resume")
            a.resume = true;
        else if (arg == "--stop-after" && i + 1 < argc)
            a.stop_after = std::strtol(argv[++i], nullptr, 10);
        else if (a.job.empty() && arg.rfind("--", 0) != 0)
            a.job = arg;
        else
            return false;
    }
    return !a.job.empty() && (!a.resume || !a.journal.empty());
}

std::string task_of(const hrcplan::Event& e) {
    return std::visit(
        [](const auto& x) -> std::string {
            if constexpr (requires { x.task; })
                return x.task;
            else
                return "";
        },
        e);
}

} // namespace

int main(int argc, char** argv) {
    Args args;
    if (!parse_args(argc, argv, args)) {
        std::cerr << "usage: cell-loop JOB [--journal PATH [--resume] [--stop-after N]]\n";
        return 2;
    }
    std::ifstream in(args.job);
    std::stringstream text;
    text << in.rdbuf();
    auto parsed = hrcplan::parse_job(text.str());
    if (!parsed.job) {
        std::cerr << hrcplan::render(parsed.diagnostics, args.job, text.str());
        return 1;
    }
    const hrcplan::Job& job = *parsed.job;
    rt::CellOptions options;
    options.journal_path = args.journal;
    options.resume = args.resume;
    auto opened = rt::Cell::open(job, rt::sha256_hex(text.str()), options);
    if (!opened.ok()) {
        std::cerr << "cell-loop: " << opened.error().message << "\n";
        return 1;
    }
    rt::Cell cell = std::move(opened).value();

    // the controller's own event queue: (time, event, attempt), earliest first
    struct Timed {
        double time;
        hrcplan::Event event;
        int attempt;
    };
    auto later = [](const Timed& a, const Timed& b) { return a.time > b.time; };
    std::priority_queue<Timed, std::vector<Timed>, decltype(later)> queue(later);
    std::map<std::string, int> current_attempt;
    double now = 0;
    // the monitor's report of a task it runs: the robot's first try at T4 fails
    // (read from the state, so that a resumed run fails it no second time)
    auto run = [&](const std::string& task) {
        auto node = hrcplan::find_node(cell.state(), task);
        double done = now + (node ? job.duration(hrcplan::origin(cell.state(), *node)) : 0);
        int attempt = ++current_attempt[task];
        bool fail = task == "T4" && node && cell.state().run(*node).failures == 0 &&
                    cell.state().run(*node).corrections == 0;
        if (fail)
            queue.push({done, hrcplan::Failed{task, hrcplan::FailureKind::restorable}, attempt});
        else
            queue.push({done, hrcplan::Succeeded{task}, attempt});
    };
    // what the cell acts on, in the order the library gives it
    auto act = [&](const std::vector<rt::Output>& outputs) {
        for (const auto& o : outputs) {
            if (const auto* s = std::get_if<rt::Start>(&o)) {
                std::cout << now << ": start " << s->task << " on " << s->actor << "\n";
                run(s->task);
            } else if (const auto* r = std::get_if<rt::Running>(&o)) {
                std::cout << now << ": " << r->task << " is still running on " << r->actor << "\n";
                run(r->task);
            } else if (const auto* a = std::get_if<rt::Abandoned>(&o)) {
                // the cell stops an abandoned task: its report, still queued, is stale
                std::cout << now << ": stop " << a->task << " on " << a->actor << " (abandoned)\n";
                ++current_attempt[a->task];
            } else if (const auto* r = std::get_if<rt::Resumed>(&o)) {
                std::cout << "resumed from " << r->events << " events\n";
            }
        }
    };
    act(cell.opening());
    // after a restart the monitor sends its last report again (at least once)
    if (const rt::Journal* j = cell.journal(); j && !j->contents().entries.empty()) {
        const rt::JournalEntry& last = j->contents().entries.back();
        auto again = cell.apply(last.event, last.id);
        bool dup = again.ok() && again.value().size() == 1 &&
                   std::holds_alternative<rt::Duplicate>(again.value()[0]);
        std::cout << "redelivered " << (last.id ? last.id->text() : "?") << ": "
                  << (dup ? "duplicate, not applied" : "applied?!") << "\n";
        if (!dup)
            return 1;
    }
    int rejected = 0;
    while (!queue.empty() && !cell.finished()) {
        auto [time, event, attempt] = queue.top();
        queue.pop();
        std::string task = task_of(event);
        if (!task.empty() && attempt != current_attempt[task])
            continue; // the report of an attempt the cell stopped
        now = time;
        auto applied = cell.apply(event, rt::EventId("e" + std::to_string(cell.accepted() + 1)));
        if (!applied.ok()) { // nothing changed: log and go on
            std::cerr << "rejected " << hrcplan::describe(event) << ": " << applied.error().message
                      << "\n";
            ++rejected;
            continue;
        }
        std::cout << now << ": " << hrcplan::describe(event) << "\n";
        act(applied.value());
        if (args.stop_after >= 0 && cell.accepted() >= static_cast<std::size_t>(args.stop_after)) {
            // a crash: no destructor, no flush of anything but what is on the journal
            std::cout << "stopped after " << cell.accepted() << " events" << std::endl;
            std::_Exit(3);
        }
    }
    // a late duplicate report is an error value, never a corrupt state
    auto dup = cell.apply(hrcplan::Succeeded{"T1"});
    std::cout << "duplicate report rejected: " << (dup.ok() ? "no" : "yes") << "\n";
    if (cell.finished()) {
        std::cout << "finished at " << now << " after " << cell.accepted() << " events\n";
        return rejected == 0 && !dup.ok() ? 0 : 1;
    }
    std::cout << "blocked: " << hrcplan::blocked(cell.state()).value_or("?") << "\n";
    return 1;
}
