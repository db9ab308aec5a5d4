// Driving SPIN (VERIFY-NOTES.md): spin -a, cc pan.c, pan; pan exits 0 even when
// it finds errors, so its report is parsed; a trail is replayed with spin -t and
// its printed events become core events.
#include <hrcplan/verify/spin.hpp>

#include <hrcplan/state.hpp>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <sys/wait.h>

namespace hrcplan::verify {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Ran {
    int code = -1;
    std::string out;
};

// Runs a shell command in `dir`, stdout and stderr together.
Ran run(const std::string& dir, const std::string& cmd) {
    std::string full = "cd '" + dir + "' && " + cmd + " 2>&1";
    Ran r;
    FILE* p = popen(full.c_str(), "r");
    if (!p)
        return r;
    std::array<char, 4096> buf{};
    while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p))
        r.out.append(buf.data(), n);
    int status = pclose(p);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

bool on_path(const std::string& tool) {
    return std::system(("command -v " + tool + " >/dev/null 2>&1").c_str()) == 0;
}

std::size_t number_before(const std::string& out, const std::string& what) {
    std::smatch m;
    if (std::regex_search(out, m, std::regex("([0-9.e+]+) " + what)))
        return static_cast<std::size_t>(std::stod(m[1]));
    return 0;
}

struct PanReport {
    std::size_t errors = 0, stored = 0, matched = 0, transitions = 0, depth = 0;
    double seconds = 0, memory_mb = 0;
    bool depth_too_small = false, out_of_memory = false, parsed = false;
    std::string violation; ///< the first error line
};

PanReport parse_pan(const std::string& out) {
    PanReport p;
    std::smatch m;
    if (std::regex_search(out, m, std::regex("depth reached ([0-9]+), errors: ([0-9]+)"))) {
        p.depth = std::stoul(m[1]);
        p.errors = std::stoul(m[2]);
        p.parsed = true;
    }
    p.stored = number_before(out, "states, stored");
    p.matched = number_before(out, "states, matched");
    p.transitions = number_before(out, "transitions \\(");
    if (std::regex_search(out, m, std::regex("pan: elapsed time ([0-9.e+-]+) seconds")))
        p.seconds = std::stod(m[1]);
    if (std::regex_search(out, m, std::regex("([0-9.]+)\\s+total actual memory usage")))
        p.memory_mb = std::stod(m[1]);
    p.depth_too_small = out.find("max search depth too small") != std::string::npos;
    p.out_of_memory = out.find("out of memory") != std::string::npos;
    if (std::regex_search(out, m, std::regex("pan:1: ([^\\n]*)")))
        p.violation = m[1];
    return p;
}

Property property_of(const std::string& violation, const std::string& search) {
    if (search == "recovery" || violation.find("i2bad") != std::string::npos)
        return Property::recovery;
    if (search == "termination")
        return Property::termination;
    if (search == "resilience")
        return Property::resilience;
    if (violation.find("fin||") != std::string::npos)
        return Property::progress;
    if (violation.find("violated fin") != std::string::npos)
        return Property::resilience;
    if (violation.find("need[") != std::string::npos)
        return Property::needed;
    if (violation.find("violated ok") != std::string::npos)
        return Property::level_rule;
    return Property::safety;
}

// The node names of the model, in its numbering (the comment at its top).
std::vector<std::string> node_names(const std::string& model) {
    std::vector<std::string> names;
    auto from = model.find("Nodes:");
    auto to = model.find("Scenarios:");
    std::istringstream in(model.substr(from + 6, to - from - 6));
    std::string word;
    while (in >> word) {
        auto eq = word.find('=');
        if (eq == std::string::npos)
            continue;
        std::size_t i = std::stoul(word.substr(0, eq));
        if (names.size() <= i)
            names.resize(i + 1);
        names[i] = word.substr(eq + 1);
    }
    return names;
}

} // namespace

std::optional<std::string> spin_missing() {
    if (!on_path("spin"))
        return "SPIN is not installed (Debian package `spin`; tools/setup.sh installs it)";
    if (!on_path("cc"))
        return "no C compiler (cc) to build SPIN's pan.c";
    return std::nullopt;
}

SpinResult spin_verify(const Job& job, const std::vector<Scenario>& scenarios, const SpinOptions& options) {
    SpinResult result;
    if (auto why = promela_unsupported(job, options.max_failures)) {
        result.complete = false;
        result.note = "not exported: " + *why;
        return result;
    }
    bool temporary = options.work_dir.empty();
    fs::path dir = temporary ? fs::temp_directory_path() / ("hrcplan-spin-" + std::to_string(::getpid()) + "-" +
                                                             std::to_string(Clock::now().time_since_epoch().count()))
                             : fs::path(options.work_dir);
    fs::create_directories(dir);
    PromelaOptions po;
    po.max_failures = options.max_failures;
    po.actor_loss = options.actor_loss;
    po.scenarios = scenarios;
    std::vector<Scenario> space = scenarios.empty() ? scenario_space(job, 4096) : scenarios;
    std::string model = export_promela(job, po);
    std::ofstream(dir / "model.pml") << model;
    auto fail = [&](std::string note, const Ran& r) {
        result.complete = false;
        result.note = std::move(note) + ": " + r.out.substr(0, 2000);
        if (temporary)
            fs::remove_all(dir);
        return result;
    };
    auto t0 = Clock::now();
    Ran a = run(dir.string(), "spin -a model.pml");
    if (a.code != 0)
        return fail("spin -a failed", a);
    // -O1 builds in half the time of -O2, which pays on small models; on large ones
    // -O2 searches five times faster (gearbox: 57 s against 11 s, tests/bench/verify_bench)
    const char* level = !options.optimize ? " -O0" : job.top_level_count() <= 20 ? " -O1" : " -O2";
    const std::string mem = std::string(level) + " -DMEMLIM=" + std::to_string(options.memory_mb);
    Ran cs = run(dir.string(), "cc -w -DNOCLAIM -DSAFETY -DCOLLAPSE" + mem + " -o pan_safety pan.c");
    if (cs.code != 0)
        return fail("compiling pan.c failed", cs);
    Ran cl;
    if (options.liveness) {
        cl = run(dir.string(), "cc -w -DCOLLAPSE" + mem + " -o pan_live pan.c");
        if (cl.code != 0)
            return fail("compiling pan.c for liveness failed", cl);
    }
    result.compile_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    // -w22: a 32 MB hash table (the default 128 MB costs more to clear than small models take to search)
    const std::string depth = " -w22 -m" + std::to_string(options.max_depth);
    auto t1 = Clock::now();
    std::vector<std::pair<std::string, std::string>> searches{{"safety", "./pan_safety" + depth}};
    if (options.liveness)
        for (const char* ltl : {"recovery", "termination", "resilience"})
            searches.emplace_back(ltl, "./pan_live -a -f -N " + std::string(ltl) + depth);
    for (const auto& [name, cmd] : searches) {
        Ran p = run(dir.string(), cmd);
        PanReport rep = parse_pan(p.out);
        if (!rep.parsed)
            return fail("pan's report could not be read (" + name + ")", p);
        if (name == "safety") {
            result.states = rep.stored;
            result.matched = rep.matched;
            result.transitions = rep.transitions;
            result.depth = rep.depth;
            result.memory_bytes = static_cast<std::size_t>(rep.memory_mb * 1024 * 1024);
        }
        if (rep.depth_too_small || rep.out_of_memory) {
            result.complete = false;
            result.note = name + " search incomplete: " +
                          (rep.depth_too_small ? "max search depth too small (raise -m)" : "out of memory");
        }
        if (rep.errors == 0)
            continue;
        result.holds = false;
        result.failed_search = name;
        // the trail, replayed: the scenario and the events the model printed
        Ran t = run(dir.string(), "spin -t -T model.pml");
        Counterexample cex;
        cex.property = property_of(rep.violation, name);
        cex.message = "SPIN, " + name + " search: " + (rep.violation.empty() ? "acceptance cycle" : rep.violation);
        auto names = node_names(model);
        std::istringstream lines(t.out);
        std::string line;
        while (std::getline(lines, line)) {
            std::istringstream w(line);
            std::string tag, kind;
            w >> tag;
            if (tag == "SCENARIO") {
                std::size_t i = 0;
                w >> i;
                if (i < space.size())
                    cex.scenario = space[i];
            } else if (tag == "EVENT") {
                std::size_t x = 0;
                w >> kind >> x;
                if (kind == "lost")
                    cex.events.push_back(ActorLost{job.actor(static_cast<ActorId>(x)).name});
                else if (x < names.size() && kind == "succeeded")
                    cex.events.push_back(Succeeded{names[x]});
                else if (x < names.size())
                    cex.events.push_back(Failed{names[x], kind == "restorable" ? FailureKind::restorable
                                                                                : FailureKind::non_restorable});
            }
        }
        result.counterexample = std::move(cex);
        break;
    }
    result.seconds = std::chrono::duration<double>(Clock::now() - t1).count();
    if (temporary)
        fs::remove_all(dir);
    return result;
}

} // namespace hrcplan::verify
