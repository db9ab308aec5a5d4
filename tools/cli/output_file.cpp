// hrcplan's output files (cli/output_file.hpp): a temporary file, fsync, rename.
#include "cli/output_file.hpp"

#include <hrcplan/runtime/journal.hpp>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <optional>
#include <pthread.h>
#include <signal.h>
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

std::string standard_stream_is_input(int fd) {
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode))
        return {};
    for (const auto& [dev, ino] : inputs)
        if (st.st_dev == dev && st.st_ino == ino)
            return std::string("standard ") + (fd == 2 ? "error" : "output") +
                   " is a file this command reads, which its output would damage; redirect it "
                   "to another file";
    return {};
}

void clear_inputs() {
    inputs.clear();
}

namespace {

// How an output is written, once every refusal was checked.
enum class Way {
    direct,       ///< a device or a FIFO: opened and written where it is
    through_proc, ///< a regular file behind a /proc link: appended through it
    replace,      ///< a regular file, or none yet: a temporary file renamed over it
};

struct Plan {
    std::string refusal; ///< why nothing may be written; empty when it may
    std::string target;  ///< where the text goes (the links followed)
    bool exists = false;
    struct stat st {};
    Way way = Way::replace;
};

Plan plan_output(const std::string& path, bool may_replace_input) {
    Plan plan;
    if (path.empty()) {
        plan.refusal = "cannot write an empty path";
        return plan;
    }
    // what the path names, links followed: a device, a FIFO or a pipe (/dev/stdout
    // into `| cat`, whose /proc link names no path) is written as it is, where
    // it is; a regular file is replaced at the end of its chain of links, and a
    // dangling link makes its target
    struct stat& st = plan.st;
    plan.exists = ::stat(path.c_str(), &st) == 0;
    std::string target = plan.exists && !S_ISREG(st.st_mode) ? path : resolve_links(path);
    if (target.empty()) {
        plan.refusal = failure(path, errno);
        return plan;
    }
    const bool through_proc = target[0] == '\x01';
    if (through_proc)
        target = path;
    if (target != path)
        plan.exists = ::stat(target.c_str(), &st) == 0;
    plan.target = target;
    const bool exists = plan.exists;
    if (exists && !may_replace_input)
        for (const auto& [dev, ino] : inputs)
            if (st.st_dev == dev && st.st_ino == ino) {
                plan.refusal = "cannot write " + path +
                               ": it is an input of this command, which it would destroy; name "
                               "another file";
                return plan;
            }
    if (exists && !S_ISREG(st.st_mode)) {
        plan.way = Way::direct;
        return plan;
    }
    // a read-only file stays read-only, as it was: for root too, who may write
    // anything, a file without any write permission is one its owner keeps
    if (exists && ((st.st_mode & 0222) == 0 || ::access(target.c_str(), W_OK) != 0)) {
        plan.refusal = failure(path, EACCES);
        return plan;
    }
    // a file a run holds (its journal is locked) is never replaced under it
    if (exists) {
        int probe = ::open(target.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
        if (probe >= 0) {
            bool held = ::flock(probe, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
            ::close(probe);
            if (held) {
                plan.refusal = "cannot write " + path +
                               ": another process holds it locked (a running hrcplan's journal?)";
                return plan;
            }
        }
    }
    if (through_proc) {
        if (may_replace_input)
            plan.refusal = "cannot write " + path +
                           ": a /proc link is a descriptor, not the file's name: name the file";
        plan.way = Way::through_proc;
        return plan;
    }
    plan.way = Way::replace;
    return plan;
}

std::filesystem::path directory_of(const std::string& target) {
    std::filesystem::path dir = std::filesystem::path(target).parent_path();
    return dir.empty() ? std::filesystem::path(".") : dir;
}

// The temporary files being written, for the handler below: an array the writer
// fills before it counts each name in (only async-signal-safe calls touch it there).
const char* const* pending_names = nullptr;
volatile std::sig_atomic_t pending_count = 0;

extern "C" void remove_temps_and_die(int signal) {
    for (std::sig_atomic_t i = 0; i < pending_count; ++i)
        ::unlink(pending_names[i]);
    ::signal(signal, SIG_DFL);
    ::raise(signal);
}

// While files are replaced, SIGINT, SIGTERM, SIGHUP and SIGQUIT (which end hrcplan
// by default) remove the temporary files before they end it, whichever thread
// takes them: each file is old or new, and no temporary file is left behind.
class TempGuard {
  public:
    static constexpr int signals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};

    /// `names` (as many as will be made) outlives the guard.
    explicit TempGuard(const char* const* names) {
        pending_count = 0;
        pending_names = names;
        struct sigaction sa {};
        sa.sa_handler = remove_temps_and_die;
        sigemptyset(&sa.sa_mask);
        for (std::size_t i = 0; i < std::size(signals); ++i) {
            struct sigaction was {};
            ::sigaction(signals[i], nullptr, &was);
            // a signal hrcplan ignores (nohup) stays ignored
            if (was.sa_handler == SIG_DFL)
                installed_[i] = ::sigaction(signals[i], &sa, &old_[i]) == 0;
        }
    }
    /// Makes the next temporary file from its pattern (`names[made]`, filled in
    /// place) and counts it in, the signals held in this thread meanwhile so that
    /// none falls between the two. Returns its descriptor, or -1 with errno.
    int make_next(char* pattern) {
        sigset_t ending, was;
        sigemptyset(&ending);
        for (int s : signals)
            sigaddset(&ending, s);
        ::pthread_sigmask(SIG_BLOCK, &ending, &was);
        int fd = ::mkstemp(pattern);
        int error = errno;
        if (fd >= 0)
            pending_count = pending_count + 1;
        ::pthread_sigmask(SIG_SETMASK, &was, nullptr);
        errno = error;
        return fd;
    }
    ~TempGuard() {
        pending_count = 0;
        for (std::size_t i = 0; i < std::size(signals); ++i)
            if (installed_[i])
                ::sigaction(signals[i], &old_[i], nullptr);
        pending_names = nullptr;
    }
    TempGuard(const TempGuard&) = delete;
    TempGuard& operator=(const TempGuard&) = delete;

  private:
    struct sigaction old_[std::size(signals)]{};
    bool installed_[std::size(signals)]{};
};

std::vector<char> temp_pattern(const Plan& plan) {
    namespace fs = std::filesystem;
    std::string name = fs::path(plan.target).filename().string();
    std::string pattern = (directory_of(plan.target) / ("." + name + ".hrcplan-XXXXXX")).string();
    std::vector<char> temp(pattern.begin(), pattern.end());
    temp.push_back('\0');
    return temp;
}

// The text in the open temporary file `fd`, which gets the old file's owner, group
// and permissions, is fsynced and closed; empty, or the message (fd closed).
std::string fill_temp(const std::string& path, const Plan& plan, int fd, std::string_view text) {
    auto give_up = [&](int error) {
        ::close(fd);
        return failure(path, error);
    };
    mode_t mode = 0;
    if (plan.exists) {
        // the file keeps its owner and group where hrcplan may give them (root
        // may; anyone may keep a group they belong to), then its permissions (a
        // change of owner clears the set-id bits)
        if (::fchown(fd, plan.st.st_uid, plan.st.st_gid) != 0)
            (void)::fchown(fd, static_cast<uid_t>(-1), plan.st.st_gid);
        mode = plan.st.st_mode & 07777;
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
    if (::close(fd) != 0)
        return failure(path, errno);
    return {};
}

void sync_directory(const std::filesystem::path& dir) {
    int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        ::fsync(dfd); // the rename is durable (a directory that cannot be synced is no error)
        ::close(dfd);
    }
}

// A device or FIFO is written where it is: one that cannot be opened for writing
// now (a FIFO nobody reads: ENXIO, not waited on; a directory) is refused.
int open_direct(const std::string& path, const Plan& plan, std::string& why) {
    int fd = ::open(plan.target.c_str(), O_WRONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0 && errno == ENXIO && S_ISFIFO(plan.st.st_mode))
        why = "cannot write " + path + ": a FIFO that nobody reads";
    else if (fd < 0)
        why = failure(path, errno);
    else if (int flags = ::fcntl(fd, F_GETFL); flags >= 0)
        ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
    return fd;
}

std::string replace_file(const std::string& path, const Plan& plan, std::string_view text) {
    std::vector<char> temp = temp_pattern(plan);
    const char* names[1] = {temp.data()};
    TempGuard guard(names); // from the temporary file's creation to the rename
    int fd = guard.make_next(temp.data());
    if (fd < 0)
        return failure(path, errno);
    if (auto why = fill_temp(path, plan, fd, text); !why.empty()) {
        ::unlink(temp.data());
        return why;
    }
    if (::rename(temp.data(), plan.target.c_str()) != 0) {
        int error = errno;
        ::unlink(temp.data());
        return failure(path, error);
    }
    sync_directory(directory_of(plan.target));
    return {};
}

} // namespace

std::vector<std::string>
write_outputs(const std::vector<std::pair<std::string, std::string>>& files) {
    std::vector<std::string> why;
    std::vector<Plan> plans;
    for (const auto& [path, text] : files) {
        plans.push_back(plan_output(path, false));
        if (!plans.back().refusal.empty())
            why.push_back(plans.back().refusal);
    }
    if (!why.empty())
        return why;
    // every file written whole to its temporary file (or, for a device, opened)
    // before any is renamed: a full disk, a FIFO nobody reads, a directory in the
    // way leave every file as it was
    std::vector<std::vector<char>> temps(files.size());
    std::vector<const char*> names;
    names.reserve(files.size());
    std::vector<int> direct(files.size(), -1);
    for (std::size_t i = 0; i < files.size(); ++i)
        if (plans[i].way == Way::replace) {
            temps[i] = temp_pattern(plans[i]);
            names.push_back(temps[i].data());
        }
    TempGuard guard(names.data());
    std::vector<std::size_t> made;
    auto undo = [&] {
        for (std::size_t i : made)
            ::unlink(temps[i].data());
        for (int fd : direct)
            if (fd >= 0)
                ::close(fd);
    };
    for (std::size_t i = 0; i < files.size() && why.empty(); ++i) {
        const auto& [path, text] = files[i];
        if (plans[i].way != Way::replace) {
            std::string refused;
            if (plans[i].way == Way::direct)
                direct[i] = open_direct(path, plans[i], refused);
            else if (::access(path.c_str(), W_OK) != 0)
                refused = failure(path, errno);
            if (!refused.empty())
                why.push_back(refused);
            continue;
        }
        int fd = guard.make_next(temps[i].data());
        if (fd < 0) {
            why.push_back(failure(path, errno));
            break;
        }
        made.push_back(i);
        if (auto bad = fill_temp(path, plans[i], fd, text); !bad.empty())
            why.push_back(bad);
    }
    if (!why.empty()) {
        undo();
        return why;
    }
    for (std::size_t i = 0; i < files.size(); ++i) {
        const auto& [path, text] = files[i];
        if (plans[i].way == Way::replace) {
            if (::rename(temps[i].data(), plans[i].target.c_str()) != 0) {
                why.push_back(failure(path, errno));
                ::unlink(temps[i].data());
            } else {
                sync_directory(directory_of(plans[i].target));
            }
        } else if (plans[i].way == Way::direct) {
            if (auto bad = write_and_close(path, direct[i], text); !bad.empty())
                why.push_back(bad);
            direct[i] = -1;
        } else if (auto bad = write_through(path, text); !bad.empty()) {
            why.push_back(bad);
        }
    }
    return why;
}

std::string write_output(const std::string& path, std::string_view text, bool may_replace_input) {
    Plan plan = plan_output(path, may_replace_input);
    if (!plan.refusal.empty())
        return plan.refusal;
    switch (plan.way) {
    case Way::direct: {
        std::string why;
        int fd = open_direct(path, plan, why);
        if (fd < 0)
            return why;
        return write_and_close(path, fd, text);
    }
    case Way::through_proc:
        return write_through(path, text);
    case Way::replace:
        break;
    }
    return replace_file(path, plan, text);
}

} // namespace hrcplan::cli
