#include "framework/output/safe_files.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

#include "framework/solve/result_sink.hpp"

namespace blocksim {

namespace fs = std::filesystem;

namespace {

std::string os_error(const std::string& what, const fs::path& p) {
  return what + " " + p.string() + ": " + std::strerror(errno);
}

// Process-wide: two threads (a sweep's runs) never try the same temporary name.
std::atomic<unsigned long> temp_counter{0};

fs::path next_temp_name(const fs::path& path) {
  fs::path t = path;
  t += "." + std::to_string(::getpid()) + "-" + std::to_string(temp_counter.fetch_add(1)) + ".tmp";
  return t;
}

}  // namespace

void write_all(int fd, const char* data, std::size_t n, const fs::path& p) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw OutputError(os_error("cannot write", p));
    }
    data += w;
    n -= static_cast<std::size_t>(w);
  }
}

int create_new_file(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd >= 0) return fd;
  if (errno == EEXIST)
    throw OutputError("cannot create " + path.string() +
                      ": something is already at that name (blocksim never writes through an existing file or link)");
  throw OutputError(os_error("cannot create", path));
}

TempFile create_temp_beside(const fs::path& path) {
  for (int attempt = 0; attempt < 1000; ++attempt) {
    TempFile t{next_temp_name(path), -1};
    t.fd = ::open(t.path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (t.fd >= 0) return t;
    if (errno != EEXIST) throw OutputError(os_error("cannot create", t.path));
  }
  throw OutputError("cannot create a temporary file beside " + path.string() + ": 1000 names taken");
}

fs::path temp_name_beside(const fs::path& path) {
  for (int attempt = 0; attempt < 1000; ++attempt) {
    fs::path t = next_temp_name(path);
    if (!something_at(t)) return t;
  }
  throw OutputError("cannot find a free temporary name beside " + path.string());
}

fs::path write_temp_beside(const fs::path& path, const std::string& text) {
  TempFile t = create_temp_beside(path);
  try {
    write_all(t.fd, text.data(), text.size(), t.path);
  } catch (...) {
    ::close(t.fd);
    ::unlink(t.path.c_str());
    throw;
  }
  if (::close(t.fd) != 0) {
    const std::string msg = os_error("cannot write", t.path) + " (disk full?)";
    ::unlink(t.path.c_str());
    throw OutputError(msg);
  }
  return t.path;
}

void write_file_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = write_temp_beside(path, text);
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string msg = "cannot rename " + tmp.string() + " to " + path.string() + ": " + std::strerror(errno);
    ::unlink(tmp.c_str());
    throw OutputError(msg);
  }
}

std::FILE* open_for_append(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw OutputError(os_error("cannot append to", path));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw OutputError("cannot append to " + path.string() + ": not a regular file");
  }
  std::FILE* f = ::fdopen(fd, "ab");
  if (!f) {
    ::close(fd);
    throw OutputError(os_error("cannot append to", path));
  }
  return f;
}

bool read_regular_file(const fs::path& path, std::string& text) {
  // O_NONBLOCK: opening a FIFO with no writer returns at once instead of waiting for one.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return false;
    throw OutputError(os_error("cannot read", path));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw OutputError("cannot read " + path.string() + ": not a regular file");
  }
  text.clear();
  char buf[65536];
  for (;;) {
    const ssize_t got = ::read(fd, buf, sizeof buf);
    if (got < 0) {
      if (errno == EINTR) continue;
      const std::string msg = os_error("cannot read", path);
      ::close(fd);
      throw OutputError(msg);
    }
    if (got == 0) break;
    text.append(buf, static_cast<std::size_t>(got));
  }
  ::close(fd);
  return true;
}

bool something_at(const fs::path& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0;
}

FolderLock::FolderLock(const fs::path& dir) {
  const fs::path p = dir / ".blocksim.lock";
  fd_ = ::open(p.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    if (errno == ELOOP)
      throw OutputError("cannot lock " + dir.string() + ": " + p.string() +
                        " is a symbolic link (blocksim never follows one)");
    throw OutputError(os_error("cannot write in " + dir.string() + ": cannot create", p));
  }
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    throw OutputError("cannot lock " + dir.string() + ": " + p.string() + " is not a regular file");
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    throw OutputError(dir.string() +
                      " is in use by another blocksim run or sweep (wait for it, or choose another --out)");
  }
}

FolderLock::~FolderLock() { ::close(fd_); }

}  // namespace blocksim
