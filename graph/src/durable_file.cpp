#include "omni/durable_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "omni/error.h"

namespace omni {

namespace {

// Removes the temporary file, then throws naming the final one and errno's reason.
[[noreturn]] void fail(const std::string& tmp, const std::string& path, const char* what) {
  const std::string reason = std::strerror(errno);
  std::remove(tmp.c_str());
  throw Error(path + ": cannot " + what + " (" + reason + ")");
}

}  // namespace

void write_file_durably(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(tmp, path, "create the temporary file of");
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0) errno = EIO;
      const int error = errno;
      ::close(fd);
      errno = error;
      fail(tmp, path, "write");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) fail(tmp, path, "write");
  publish_file_durably(tmp, path);
}

void publish_file_durably(const std::string& written, const std::string& path) {
  const int fd = ::open(written.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(written, path, "reopen the temporary file of");
  if (::fsync(fd) != 0) {
    const int error = errno;
    ::close(fd);
    errno = error;
    fail(written, path, "write");
  }
  ::close(fd);
  if (std::rename(written.c_str(), path.c_str()) != 0) fail(written, path, "rename the finished file to");
}

}  // namespace omni
