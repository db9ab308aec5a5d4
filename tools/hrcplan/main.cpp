#include "cli/commands.hpp"

#include <csignal>
#include <cstdio>
#include <exception>
#include <iostream>
#include <new>
#include <signal.h>

// cli::run catches what a command throws; this catches the rest (the argument
// vector, the streams): exit 3, never 1, which means "a property fails".
int main(int argc, char** argv) {
    // past `ulimit -f` a write fails with EFBIG, which every output reports
    // (naming its file, exit 2), instead of SIGXFSZ killing hrcplan without a word
    std::signal(SIGXFSZ, SIG_IGN);
    // a reader that goes away (`hrcplan fmt big.job | head -c 1`) makes a write fail
    // with EPIPE, reported as for /dev/full (exit 2), instead of SIGPIPE killing
    // hrcplan (exit 141). A handler, not SIG_IGN: the programs hrcplan runs (spin,
    // cc, dot) get the default action back at exec, as they expect.
    struct sigaction on_pipe {};
    on_pipe.sa_handler = [](int) {};
    sigemptyset(&on_pipe.sa_mask);
    ::sigaction(SIGPIPE, &on_pipe, nullptr);
    try {
        std::vector<std::string> args(argv + 1, argv + argc);
        int rc = hrcplan::cli::run(args, std::cout, std::cerr);
        // standard output is an output too: `hrcplan fmt x.job > /dev/full` fails
        if (!std::cout.flush()) {
            std::fputs("hrcplan: cannot write standard output\n", stderr);
            return rc == hrcplan::cli::internal ? rc : hrcplan::cli::usage;
        }
        return rc;
    } catch (const std::bad_alloc&) {
        std::fputs("hrcplan: internal error: out of memory\n", stderr);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "hrcplan: internal error: %s\n", e.what());
    } catch (...) {
        std::fputs("hrcplan: internal error\n", stderr);
    }
    return hrcplan::cli::internal;
}
