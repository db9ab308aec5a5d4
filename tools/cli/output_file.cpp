// hrcplan's output files (cli/output_file.hpp): a temporary file, fsync, rename.
#include "cli/output_file.hpp"

#include <hrcplan/runtime/journal.hpp>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

namespace hrcplan::cli {

namespace {

std::string failure(const std::string& path, int error) {
    return "cannot write " + path + ": " + std::strerror(error);
}

// the files the command read, by device and inode
thread_local std::vector<std::pair<dev_t, ino_t>> inputs;

// Where a write to `path` lands: the last link of a chain of symbolic links,
// followed even when it dangles (its target is then created). Empty with errno
// set when the chain is longer than 40 links or a link cannot be read.
std::string resolve_links(const std::string& path) {
    namespace fs = std::filesystem;
    fs::path at = path;
    for (int hops = 0; hops <= 40; ++hops) {
        struct stat ls {};
        if (::lstat(at.c_str(), &ls) != 0 || !S_ISLNK(ls.st_mode))
            return at.string();
        // a /proc link (/dev/stdout -> /proc/self/fd/1) is a descriptor, not a
        // name: its text may name another file (`f (deleted)`, or a file a shell
        // opened with >>); it is written through as it is
        if (at.string().rfind("/proc/", 0) == 0)
            return "\x01" + path;
        std::error_code ec;
        fs::path to = fs::read_symlink(at, ec);
        if (ec) {
            errno = ec.value();
            return {};
        }
        at = to.is_absolute() ? to : at.parent_path() / to;
    }
    errno = ELOOP;
    return {};
}

// `text` to the open `fd`, which is then closed: the first error, in words.
std::string write_and_close(const std::string& path, int fd, std::string_view text) {
    bool good = runtime::write_fully(fd, text);
    int error = errno;
    if (::close(fd) != 0 && good) {
        good = false;
        error = errno;
    }
    return good ? std::string() : failure(path, error);
}

// A regular file reached through a /proc link (`-o /dev/stdout > out.txt`,
// `>> log`): written through the descriptor, appended as the shell opened it,
// never replaced by a rename (which would also replace a log being appended to).
std::string write_through(const std::string& path, std::string_view text) {
    int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
    if (fd < 0)
        return failure(path, errno);
    return write_and_close(path, fd, text);
}

} // namespace

void note_input(const std::string& path) {
    struct stat st {};
    // `-` is standard input: a file redirected to it (`export - -o a.job < a.job`)
    // is an input like a named one; a pipe's inode names no file, and is harmless
    if (path == "-" ? ::fstat(0, &st) == 0 : ::stat(path.c_str(), &st) == 0)
        inputs.emplace_back(st.st_dev, st.st_ino);
}

void clear_inputs() {
    inputs.clear();
}

std::string write_output(const std::string& path, std::string_view text, bool may_replace_input) {
    namespace fs = std::filesystem;
    if (path.empty())
        return "cannot write an empty path";
    // what the path names, links followed: a device, a FIFO or a pipe (/dev/stdout
    // into `| cat`, whose /proc link names no path) is written as it is, where
    // it is; a regular file is replaced at the end of its chain of links, and a
    // dangling link makes its target
    struct stat st {};
    bool exists = ::stat(path.c_str(), &st) == 0;
    std::string target = exists && !S_ISREG(st.st_mode) ? path : resolve_links(path);
    if (target.empty())
        return failure(path, errno);
    const bool through_proc = target[0] == '\x01';
    if (through_proc)
        target = path;
    if (target != path)
        exists = ::stat(target.c_str(), &st) == 0;
    if (exists && !may_replace_input)
        for (const auto& [dev, ino] : inputs)
            if (st.st_dev == dev && st.st_ino == ino)
                return "cannot write " + path +
                       ": it is an input of this command, which it would destroy; name "
                       "another file";
    if (exists && !S_ISREG(st.st_mode)) {
        // a device or a FIFO: nothing to replace, written as it is; a FIFO nobody
        // reads is refused at once (ENXIO) instead of blocking
        int fd = ::open(target.c_str(), O_WRONLY | O_CLOEXEC | O_NONBLOCK);
        if (fd < 0 && errno == ENXIO)
            return "cannot write " + path + ": a FIFO that nobody reads";
        if (fd < 0)
            return failure(path, errno);
        if (int flags = ::fcntl(fd, F_GETFL); flags >= 0)
            ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
        return write_and_close(path, fd, text);
    }
    // a read-only file stays read-only, as it was: for root too, who may write
    // anything, a file without any write permission is one its owner keeps
    if (exists && ((st.st_mode & 0222) == 0 || ::access(target.c_str(), W_OK) != 0))
        return failure(path, EACCES);
    // a file a run holds (its journal is locked) is never replaced under it
    if (exists) {
        int probe = ::open(target.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
        if (probe >= 0) {
            bool held = ::flock(probe, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
            ::close(probe);
            if (held)
                return "cannot write " + path +
                       ": another process holds it locked (a running hrcplan's journal?)";
        }
    }
    if (through_proc) {
        if (may_replace_input)
            return "cannot write " + path +
                   ": a /proc link is a descriptor, not the file's name: name the file";
        return write_through(path, text);
    }
    fs::path dir = fs::path(target).parent_path();
    if (dir.empty())
        dir = ".";
    std::string name = fs::path(target).filename().string();
    std::string pattern = (dir / ("." + name + ".hrcplan-XXXXXX")).string();
    std::vector<char> temp(pattern.begin(), pattern.end());
    temp.push_back('\0');
    int fd = ::mkstemp(temp.data());
    if (fd < 0)
        return failure(path, errno);
    auto give_up = [&](int error) {
        ::close(fd);
        ::unlink(temp.data());
        return failure(path, error);
    };
    mode_t mode = 0;
    if (exists) {
        mode = st.st_mode & 07777;
    } else {
        mode_t mask = ::umask(0);
        ::umask(mask);
        mode = 0666 & ~mask;
    }
    if (::fchmod(fd, mode) != 0)
        return give_up(errno);
    if (!runtime::write_fully(fd, text))
        return give_up(errno);
    if (::fsync(fd) != 0)
        return give_up(errno);
    if (::close(fd) != 0) {
        int error = errno;
        ::unlink(temp.data());
        return failure(path, error);
    }
    if (::rename(temp.data(), target.c_str()) != 0) {
        int error = errno;
        ::unlink(temp.data());
        return failure(path, error);
    }
    int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        ::fsync(dfd); // the rename is durable (a directory that cannot be synced is no error)
        ::close(dfd);
    }
    return {};
}

} // namespace hrcplan::cli
