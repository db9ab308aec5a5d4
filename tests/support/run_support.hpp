// Helpers for tests that run `hrcplan run` as a process: a child with pipes, and
// a complete event stream for the casing job.
#pragma once

#include "../unit/test_util.hpp"

#include <hrcplan/scheduler.hpp>

#include <nlohmann/json.hpp>

#include <csignal>
#include <cstdlib>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace hrcplan::testing {

// A child process with pipes to its stdin and from its stdout.
struct Child {
    pid_t pid = -1;
    int in = -1, out = -1;
    std::string buffer;

    explicit Child(const std::vector<std::string>& args) {
        int to[2], from[2];
        EXPECT_EQ(pipe(to), 0);
        EXPECT_EQ(pipe(from), 0);
        pid = fork();
        if (pid == 0) {
            dup2(to[0], 0);
            dup2(from[1], 1);
            close(to[1]);
            close(from[0]);
            std::vector<char*> argv;
            for (const auto& a : args)
                argv.push_back(const_cast<char*>(a.c_str()));
            argv.push_back(nullptr);
            execv(argv[0], argv.data());
            _exit(127);
        }
        close(to[0]);
        close(from[1]);
        in = to[1];
        out = from[0];
    }
    void send(const std::string& line) {
        std::string l = line + "\n";
        ASSERT_EQ(write(in, l.data(), l.size()), static_cast<ssize_t>(l.size()));
    }
    void close_input() {
        if (in >= 0)
            close(in);
        in = -1;
    }
    // every line until EOF
    std::vector<std::string> lines() {
        char buf[4096];
        ssize_t n;
        while ((n = read(out, buf, sizeof buf)) > 0)
            buffer.append(buf, static_cast<std::size_t>(n));
        std::vector<std::string> out_lines;
        std::istringstream s(buffer);
        std::string l;
        while (std::getline(s, l))
            out_lines.push_back(l);
        return out_lines;
    }
    int wait_exit() {
        int status = 0;
        waitpid(pid, &status, 0);
        reaped = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
    }
    void kill9() { ::kill(pid, SIGKILL); }
    bool reaped = false;
    // a test that stops early leaves no process behind
    ~Child() {
        if (pid > 0 && !reaped) {
            ::kill(pid, SIGKILL);
            waitpid(pid, nullptr, 0);
        }
        close_input();
        if (out >= 0)
            close(out);
    }
};

// the binary under test; HRCPLAN_TEST_BINARY runs the tests against another build
// (for instance main's, to see a new test fail there)
inline std::string binary() {
    if (const char* other = std::getenv("HRCPLAN_TEST_BINARY"); other && *other)
        return other;
    return HRCPLAN_BINARY;
}

// A complete run of the casing job driven through the core: the first running
// task (by node) reports each time; T4's first attempt fails restorably.
inline std::vector<std::string> casing_events() {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    State s = schedule(start(job, full_scenario(job)).value()).state;
    std::vector<std::string> events;
    bool failed_once = false;
    while (!finished(s)) {
        NodeId x = no_node;
        for (NodeId y = 0; y < s.node_count() && x == no_node; ++y)
            if (s.status(y) == Status::running)
                x = y;
        if (x == no_node)
            break;
        std::string name(node_name(s, x));
        Event e = Succeeded{name};
        nlohmann::json j{{"event", "succeeded"}, {"task", name}};
        if (name == "T4" && !failed_once) {
            failed_once = true;
            e = Failed{name, FailureKind::restorable};
            j = {{"event", "failed"}, {"task", name}, {"kind", "restorable"}};
        }
        s = schedule(observe(s, e).value()).state;
        events.push_back(j.dump());
    }
    return events;
}

} // namespace hrcplan::testing
