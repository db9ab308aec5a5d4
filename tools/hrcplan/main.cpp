#include "cli/commands.hpp"

#include <cstdio>
#include <exception>
#include <iostream>
#include <new>

// cli::run catches what a command throws; this catches the rest (the argument
// vector, the streams): exit 3, never 1, which means "a property fails".
int main(int argc, char** argv) {
    try {
        std::vector<std::string> args(argv + 1, argv + argc);
        return hrcplan::cli::run(args, std::cout, std::cerr);
    } catch (const std::bad_alloc&) {
        std::fputs("hrcplan: internal error: out of memory\n", stderr);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "hrcplan: internal error: %s\n", e.what());
    } catch (...) {
        std::fputs("hrcplan: internal error\n", stderr);
    }
    return hrcplan::cli::internal;
}
