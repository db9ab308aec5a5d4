#include "cli/commands.hpp"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <exception>
#include <fcntl.h>
#include <iostream>
#include <new>
#include <signal.h>
#include <unistd.h>

// cli::run catches what a command throws; this catches the rest (the argument
// vector, the streams): exit 3, never 1, which means "a property fails".
int main(int argc, char** argv) {
    // A closed standard descriptor would be taken by the next file hrcplan opens
    // (`run --journal j >&-` wrote its output lines into the journal): each one
    // closed is opened on /dev/null, read-only, so that a write to it fails as an
    // unwritable output does (exit 2) and a read ends at once.
    for (int fd = 0; fd <= 2; ++fd)
        if (::fcntl(fd, F_GETFD) < 0 && errno == EBADF) {
            int null = ::open("/dev/null", O_RDONLY);
            if (null >= 0 && null != fd) {
                ::dup2(null, fd);
                ::close(null);
            }
        }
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
