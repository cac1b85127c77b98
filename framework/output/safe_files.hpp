// Creating the files blocksim writes so that nothing already at a name is followed or
// reused: a symbolic link, a FIFO or a file someone else put there is never opened for
// writing, truncated or taken as a lock. Every writer of a results folder, a sweep folder,
// a plot or a drawing goes through these.
//
// - New files are created with O_CREAT | O_EXCL (which never follows a link), so a name
//   that exists is an error, not a target.
// - Temporary files get names of their own (NAME.<pid>-<n>.tmp, created with O_EXCL, the
//   next n when taken) and are renamed over NAME at the end; rename(2) replaces a link
//   at NAME, it does not write through it.
// - Lock files are opened with O_NOFOLLOW | O_NONBLOCK and must be regular files.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>

namespace blocksim {

// Creates `path` as a new, empty regular file for writing (mode 0644) and returns its
// descriptor (close-on-exec). Throws OutputError naming the file when anything is at that
// name already, or when it cannot be created.
int create_new_file(const std::filesystem::path& path);

// A fresh temporary file beside `path`: its name is path's plus ".<pid>-<n>.tmp", a name
// no other file has (created with O_EXCL). Throws OutputError.
struct TempFile {
  std::filesystem::path path;
  int fd = -1;
};
TempFile create_temp_beside(const std::filesystem::path& path);

// A name beside `path` for a temporary file that another library creates exclusively
// (HDF5's H5F_ACC_EXCL): path's plus ".<pid>-<n>.tmp", not taken when returned.
std::filesystem::path temp_name_beside(const std::filesystem::path& path);

// A temporary file beside `path` (create_temp_beside) holding `text`, closed; its path.
// Throws OutputError (the file removed).
std::filesystem::path write_temp_beside(const std::filesystem::path& path, const std::string& text);

// Writes text to path atomically: a temporary file of its own in the same folder, then
// rename. A link at `path` is replaced, not followed. Throws OutputError.
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

// Writes all n bytes to fd (again after EINTR and short writes); `path` names it in the
// OutputError thrown on failure.
void write_all(int fd, const char* data, std::size_t n, const std::filesystem::path& path);

// Opens an existing regular file to append to (O_APPEND | O_NOFOLLOW | O_NONBLOCK): a
// link, FIFO or device at `path` is refused. Throws OutputError.
std::FILE* open_for_append(const std::filesystem::path& path);

// Reads a whole regular file into `text`. Returns false when nothing is at `path`; throws
// OutputError when something is there that is not a regular file (a FIFO would block the
// read forever, a device would never end) or cannot be read. Links are followed.
bool read_regular_file(const std::filesystem::path& path, std::string& text);

// Whether anything (a file, a folder, a link, even a dangling one) is at `path`.
bool something_at(const std::filesystem::path& path);

// An exclusive flock(2) on DIR/.blocksim.lock for the object's life (released when the
// process ends however it ends). The lock file must be a regular file: a link or a FIFO of
// that name is refused, never followed. Throws OutputError, saying the folder is in use
// when another process holds the lock.
class FolderLock {
 public:
  explicit FolderLock(const std::filesystem::path& dir);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace blocksim
