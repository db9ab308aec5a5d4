// hrcplan's output files (cli/output_file.hpp): a temporary file, fsync, rename.
#include "cli/output_file.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

namespace hrcplan::cli {

namespace {

bool write_all(int fd, std::string_view text) {
    const char* p = text.data();
    std::size_t left = text.size();
    while (left) {
        ssize_t n = ::write(fd, p, left);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0) {
            if (n == 0)
                errno = EIO;
            return false;
        }
        p += n;
        left -= static_cast<std::size_t>(n);
    }
    return true;
}

std::string failure(const std::string& path, int error) {
    return "cannot write " + path + ": " + std::strerror(error);
}

} // namespace

std::string write_output(const std::string& path, std::string_view text) {
    namespace fs = std::filesystem;
    if (path.empty())
        return "cannot write an empty path";
    std::string target = path;
    struct stat st {};
    bool exists = ::stat(path.c_str(), &st) == 0;
    if (exists && !S_ISREG(st.st_mode)) {
        // a device or a FIFO: nothing to replace, written as it is
        int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
        if (fd < 0)
            return failure(path, errno);
        bool good = write_all(fd, text);
        int error = errno;
        if (::close(fd) != 0 && good) {
            good = false;
            error = errno;
        }
        return good ? std::string() : failure(path, error);
    }
    if (exists && ::access(path.c_str(), W_OK) != 0)
        return failure(path, errno); // a read-only file stays read-only, as it was
    std::error_code ec;
    if (exists && fs::is_symlink(path, ec)) {
        auto resolved = fs::canonical(path, ec);
        if (!ec)
            target = resolved.string();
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
    if (!write_all(fd, text))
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
