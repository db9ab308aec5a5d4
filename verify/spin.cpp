// Driving SPIN (docs/verification.md#spin): spin -a, cc pan.c, pan; pan exits 0 even when
// it finds errors, so its report is parsed; a trail is replayed with spin -t and
// its printed events become core events.
#include <hrcplan/verify/spin.hpp>

#include <hrcplan/state.hpp>

#include <array>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <poll.h>
#include <regex>
#include <signal.h>
#include <spawn.h>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace hrcplan::verify {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Ran {
    int code = -1;
    std::string out;
    bool timed_out = false;   ///< killed at the deadline
    bool stopped = false;     ///< killed once its output held `stop_at`
    bool interrupted = false; ///< killed because hrcplan got SIGINT or SIGTERM
};

// SIGINT or SIGTERM, caught while spin_verify runs (StopSignals): the running
// program's process group is sent the signal and killed, the temporary directory
// removed, and then the signal raised again with its old disposition.
volatile std::sig_atomic_t stop_signal = 0;

extern "C" void spin_on_stop_signal(int sig) {
    stop_signal = sig;
}

struct StopSignals {
    struct sigaction old_int {};
    struct sigaction old_term {};
    StopSignals() {
        stop_signal = 0;
        struct sigaction sa {};
        sa.sa_handler = spin_on_stop_signal;
        sigemptyset(&sa.sa_mask);
        sa.sa_flags = 0; // no SA_RESTART: a blocked poll or read returns at once
        ::sigaction(SIGINT, &sa, &old_int);
        ::sigaction(SIGTERM, &sa, &old_term);
    }
    StopSignals(const StopSignals&) = delete;
    StopSignals& operator=(const StopSignals&) = delete;
    ~StopSignals() {
        ::sigaction(SIGINT, &old_int, nullptr);
        ::sigaction(SIGTERM, &old_term, nullptr);
        if (int sig = stop_signal) {
            stop_signal = 0;
            ::raise(sig); // as if it had come now: by default, hrcplan ends by it
        }
    }
};

// Runs a program from an argument vector (no shell: paths may hold any
// character) in `dir`, stdout and stderr together. At the deadline the program and
// whatever it started (cc's passes: its own process group) are killed.
// With `stop_at`, the program is killed once its output holds that text (what
// follows is not read): a trail replayed past an assertion inside a d_step can
// loop there for ever, printing as it goes (issue 32's faulty models did).
Ran run(const std::string& dir, const std::vector<std::string>& argv,
        Clock::time_point deadline = Clock::time_point::max(), const std::string& stop_at = {}) {
    Ran r;
    if (stop_signal) { // nothing more is started once hrcplan is asked to stop
        r.interrupted = true;
        r.out = "stopped by a signal";
        return r;
    }
    int fd[2];
    if (::pipe(fd) != 0) {
        r.out = std::string("pipe: ") + std::strerror(errno);
        return r;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addclose(&actions, fd[0]);
    posix_spawn_file_actions_adddup2(&actions, fd[1], 1);
    posix_spawn_file_actions_adddup2(&actions, fd[1], 2);
    posix_spawn_file_actions_addclose(&actions, fd[1]);
    posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
    std::vector<char*> args;
    for (const auto& a : argv)
        args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);
    // the programs' own temporary files (cc's ccXXXXXX.s) in `dir` too: a search
    // stopped by a signal or the deadline kills cc, and what it left goes with the
    // directory instead of staying in /tmp
    std::vector<std::string> env_text;
    for (char** e = environ; *e; ++e)
        if (std::strncmp(*e, "TMPDIR=", 7) != 0)
            env_text.emplace_back(*e);
    {
        std::error_code ec;
        env_text.push_back("TMPDIR=" + std::filesystem::absolute(dir, ec).string());
    }
    std::vector<char*> env;
    for (auto& e : env_text)
        env.push_back(e.data());
    env.push_back(nullptr);
    pid_t pid = 0;
    int rc = posix_spawnp(&pid, args[0], &actions, &attr, args.data(), env.data());
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
    ::close(fd[1]);
    if (rc != 0) {
        ::close(fd[0]);
        r.out = "cannot run " + argv[0] + ": " + std::strerror(rc);
        return r;
    }
    std::array<char, 4096> buf{};
    for (;;) {
        if (!r.timed_out && !r.interrupted) {
            long long wait = 200; // how often a caught signal is looked at, at most
            if (deadline != Clock::time_point::max())
                wait = std::min<long long>(
                    wait,
                    std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now())
                        .count());
            pollfd p{fd[0], POLLIN, 0};
            const int ready = wait > 0 ? ::poll(&p, 1, static_cast<int>(wait)) : 0;
            if (int sig = stop_signal) {
                r.interrupted = true;
                ::kill(-pid, sig);     // forwarded to the group: cc and its passes, or pan
                ::kill(-pid, SIGKILL); // and nothing of it outlives hrcplan
                continue;
            }
            if (ready < 0 && errno == EINTR)
                continue;
            if (ready == 0) {
                if (deadline == Clock::time_point::max() || Clock::now() < deadline)
                    continue;
                r.timed_out = true;
                ::kill(-pid, SIGKILL); // the group: cc and its passes, or pan
                continue;              // read what is left, up to the end of the pipe
            }
        }
        ssize_t n = ::read(fd[0], buf.data(), buf.size());
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            break;
        const std::size_t before = r.out.size();
        r.out.append(buf.data(), static_cast<std::size_t>(n));
        if (!stop_at.empty() && !r.stopped &&
            r.out.find(stop_at, before > stop_at.size() ? before - stop_at.size() : 0) !=
                std::string::npos) {
            r.stopped = true;
            ::kill(-pid, SIGKILL);
            break;
        }
    }
    ::close(fd[0]);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

// An executable named `tool` in a directory of PATH.
bool on_path(const std::string& tool) {
    const char* path = std::getenv("PATH");
    std::istringstream dirs(path ? path : "/usr/bin:/bin");
    std::string d;
    while (std::getline(dirs, d, ':'))
        if (!d.empty() && ::access((fs::path(d) / tool).c_str(), X_OK) == 0)
            return true;
    return false;
}

// The size of the model's state vector, in bytes, from its declarations (for
// pan's VECTORSZ): every byte, short and int array and scalar that is not hidden.
std::size_t state_vector_bytes(const std::string& model) {
    std::size_t bytes = 64; // pan's own bookkeeping
    std::istringstream in(model);
    std::string line;
    std::map<std::string, std::size_t> defines;
    std::regex define("^#define ([A-Z_]+) ([0-9]+)$");
    std::regex decl("(bit|byte|short|int)\\s+([a-z_]+)(\\[([A-Z0-9_ *]+)\\])?;");
    while (std::getline(in, line)) {
        std::smatch m;
        if (std::regex_match(line, m, define)) {
            defines[m[1]] = std::stoul(m[2]);
            continue;
        }
        if (line.rfind("hidden", 0) == 0 || line.rfind("inline", 0) == 0 ||
            line.rfind("  ", 0) == 0)
            continue;
        for (auto it = std::sregex_iterator(line.begin(), line.end(), decl);
             it != std::sregex_iterator(); ++it) {
            const auto& d = *it;
            std::size_t count = 1;
            if (d[4].matched) {
                count = 1;
                std::istringstream dims(d[4].str());
                std::string factor;
                while (std::getline(dims, factor, '*')) {
                    factor.erase(0, factor.find_first_not_of(' '));
                    factor.erase(factor.find_last_not_of(' ') + 1);
                    count *= defines.count(factor) ? defines[factor]
                                                   : std::strtoul(factor.c_str(), nullptr, 10);
                }
            }
            std::string type = d[1];
            bytes += type == "int"     ? 4 * count
                     : type == "short" ? 2 * count
                                       : count; // bits take a byte each, at most
        }
    }
    return bytes;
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

SpinResult spin_verify(const Job& job, const std::vector<Scenario>& scenarios,
                       const SpinOptions& options) {
    SpinResult result;
    if (auto why = promela_unsupported(job, options.max_failures)) {
        result.complete = false;
        result.note = "not exported: " + *why;
        return result;
    }
    // declared before the directory's guard, so destroyed after it: on SIGINT or
    // SIGTERM the directory is gone before the signal is raised again
    StopSignals signals;
    bool temporary = options.work_dir.empty();
    fs::path dir;
    struct RemoveDirectory {
        const fs::path& dir;
        const bool& temporary;
        ~RemoveDirectory() {
            std::error_code ec;
            if (temporary && !dir.empty())
                fs::remove_all(dir, ec);
        }
    } remove_directory{dir, temporary};
    if (temporary) {
        // a fresh private directory (mkdtemp), not a predictable name
        std::string templ = (fs::temp_directory_path() / "hrcplan-spin-XXXXXX").string();
        if (!::mkdtemp(templ.data())) {
            result.complete = false;
            result.note = "cannot make a temporary directory: " + std::string(std::strerror(errno));
            return result;
        }
        dir = templ;
    } else {
        dir = fs::path(options.work_dir);
        std::error_code ec;
        fs::create_directories(dir, ec);
        if (ec) {
            result.complete = false;
            result.note = "cannot make " + dir.string() + ": " + ec.message();
            return result;
        }
    }
    PromelaOptions po;
    po.max_failures = options.max_failures;
    po.actor_loss = options.actor_loss;
    po.scenarios = scenarios;
    std::vector<Scenario> space = scenarios.empty() ? scenario_space(job, 4096) : scenarios;
    std::string model = export_promela(job, po);
    if (options.rewrite_model)
        options.rewrite_model(model);
    std::ofstream(dir / "model.pml") << model;
    auto fail = [&](std::string note, const Ran& r) {
        result.complete = false;
        result.note = r.timed_out ? "stopped at " + options.deadline_name + ": " + note
                                  : std::move(note) + ": " + r.out.substr(0, 2000);
        if (temporary)
            fs::remove_all(dir);
        return result;
    };
    const auto run = [&options](const std::string& in, const std::vector<std::string>& argv) {
        return verify::run(in, argv, options.deadline);
    };
    auto t0 = Clock::now();
    if (t0 >= options.deadline) {
        result.complete = false;
        result.note = "not started: " + options.deadline_name + " had passed";
        if (temporary)
            fs::remove_all(dir);
        return result;
    }
    Ran a = run(dir.string(), {"spin", "-a", "model.pml"});
    if (a.code != 0 || a.timed_out)
        return fail(a.timed_out ? "spin -a did not finish" : "spin -a failed", a);
    // -O1 builds in half the time of -O2, which pays on small models; on large ones
    // -O2 searches five times faster (gearbox: 57 s against 11 s, tests/bench/verify_bench)
    const char* level = !options.optimize ? "-O0" : job.top_level_count() <= 20 ? "-O1" : "-O2";
    // pan's state vector holds 1024 bytes by default: size it from the model
    const std::size_t vector = std::max<std::size_t>(1024, 2 * state_vector_bytes(model));
    std::vector<std::string> cc{"cc", "-w", level, "-DMEMLIM=" + std::to_string(options.memory_mb),
                                "-DVECTORSZ=" + std::to_string(vector)};
    auto compile = [&](std::vector<std::string> flags, const std::string& out) {
        std::vector<std::string> args = cc;
        args.insert(args.end(), flags.begin(), flags.end());
        args.insert(args.end(), {"-o", out, "pan.c"});
        return run(dir.string(), args);
    };
    using Storage = SpinOptions::Storage;
    const std::string storage = options.storage == Storage::hash_compact ? "-DHC4"
                                : options.storage == Storage::bitstate   ? "-DBITSTATE"
                                                                         : "-DCOLLAPSE";
    Ran cs = compile({"-DNOCLAIM", "-DSAFETY", storage}, "pan_safety");
    if (cs.code != 0 || cs.timed_out)
        return fail(cs.timed_out ? "pan.c was still compiling" : "compiling pan.c failed", cs);
    Ran cl;
    if (options.liveness) {
        cl = compile({storage}, "pan_live");
        if (cl.code != 0 || cl.timed_out)
            return fail(cl.timed_out ? "pan.c was still compiling (liveness)"
                                     : "compiling pan.c for liveness failed",
                        cl);
    }
    result.compile_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    // -w22: a 32 MB hash table (the default 128 MB costs more to clear than small models take to
    // search)
    const std::string depth = "-m" + std::to_string(options.max_depth);
    auto t1 = Clock::now();
    // bitstate: -w30, a 128 MB bit array
    const std::string hash = options.storage == Storage::bitstate ? "-w30" : "-w22";
    std::vector<std::pair<std::string, std::vector<std::string>>> searches{
        {"safety", {"./pan_safety", hash, depth}}};
    if (options.liveness)
        for (const char* ltl : {"recovery", "termination", "resilience"})
            searches.push_back({ltl, {"./pan_live", "-a", "-f", "-N", ltl, hash, depth}});
    for (const auto& [name, cmd] : searches) {
        Ran p = run(dir.string(), cmd);
        if (p.timed_out) {
            result.complete = false;
            result.note = "stopped at " + options.deadline_name + " in the " + name + " search";
            break;
        }
        if (p.out.find("VECTORSZ too small") != std::string::npos)
            return fail("pan's state vector is too small for this model (" + name + ")", p);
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
            result.note =
                name + " search incomplete: " +
                (rep.depth_too_small ? "max search depth too small (raise -m)" : "out of memory");
        }
        if (rep.errors == 0)
            continue;
        result.holds = false;
        result.failed_search = name;
        // the trail, replayed: the scenario and the events the model printed
        // the trail up to its error (spin -t goes on past an assertion in a d_step,
        // and may loop there), within a minute and the run's deadline
        Ran t = verify::run(dir.string(), {"spin", "-t", "-T", "model.pml"},
                            std::min(options.deadline, Clock::now() + std::chrono::seconds(60)),
                            ", Error: ");
        Counterexample cex;
        cex.property = property_of(rep.violation, name);
        cex.message = "SPIN, " + name +
                      " search: " + (rep.violation.empty() ? "acceptance cycle" : rep.violation);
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
                    cex.events.push_back(Failed{names[x], kind == "restorable"
                                                              ? FailureKind::restorable
                                                              : FailureKind::non_restorable});
            }
        }
        if (cex.scenario.present.empty()) // no trail to replay: nothing was established
            return fail(
                "SPIN reported an error without a trail that names a scenario (" + name + ")", t);
        result.counterexample = std::move(cex);
        break;
    }
    result.seconds = std::chrono::duration<double>(Clock::now() - t1).count();
    if (options.storage == Storage::bitstate && result.holds && result.complete) {
        // a counterexample from a bitstate search is real; "no error" covers only what the bits
        // kept apart
        result.complete = false;
        result.note = "bitstate search (-DBITSTATE): coverage is not exhaustive, so no error found "
                      "proves nothing";
    } else if (options.storage == Storage::hash_compact && result.note.empty()) {
        result.note =
            "hash compaction (-DHC4): a state may have been missed, with a small probability";
    }
    if (temporary)
        fs::remove_all(dir);
    return result;
}

} // namespace hrcplan::verify
