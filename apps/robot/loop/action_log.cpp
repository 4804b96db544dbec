#include "loop/action_log.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "omni/durable_file.h"
#include "omni/error.h"

namespace omni::robot {

namespace {
// npy 1.0: magic, version, uint16 header length, then the header dict padded with spaces
// to a fixed size so close() can rewrite it in place with the final row count.
constexpr std::size_t kHeaderBytes = 128;
}  // namespace

ActionLog::ActionLog(const std::string& path, std::size_t dof)
    : path_(path), dof_(dof), buffer_(1 << 16), row_(dof + 1) {
  file_ = std::fopen((path + ".tmp").c_str(), "wb");
  check(file_ != nullptr, "cannot write " + path + ".tmp: " + std::strerror(errno));
  std::setvbuf(file_, buffer_.data(), _IOFBF, buffer_.size());
  write_header();
}

ActionLog::~ActionLog() {
  try {
    close();
  } catch (const Error&) {
    // Destructors must not throw; close() explicitly to see the error.
  }
}

void ActionLog::write_header() {
  char header[kHeaderBytes];
  std::memset(header, ' ', sizeof header);
  std::memcpy(header, "\x93NUMPY\x01\x00", 8);
  const unsigned short dict_bytes = kHeaderBytes - 10;
  header[8] = static_cast<char>(dict_bytes & 0xff);
  header[9] = static_cast<char>(dict_bytes >> 8);
  char dict[kHeaderBytes];
  const int n = std::snprintf(dict, sizeof dict, "{'descr': '<f8', 'fortran_order': False, 'shape': (%zu, %zu), }",
                              rows_, dof_ + 1);
  std::memcpy(header + 10, dict, static_cast<std::size_t>(std::min<int>(n, dict_bytes - 1)));
  header[kHeaderBytes - 1] = '\n';
  if (std::fwrite(header, 1, sizeof header, file_) != sizeof header) write_failed_ = true;
}

void ActionLog::append(double time_s, std::span<const double> command) {
  if (!file_) return;
  row_[0] = time_s;
  std::copy_n(command.begin(), std::min(command.size(), dof_), row_.begin() + 1);
  // Little-endian hosts only (x86-64, aarch64): the doubles are written as they lie.
  if (std::fwrite(row_.data(), sizeof(double), row_.size(), file_) != row_.size()) write_failed_ = true;
  ++rows_;
}

void ActionLog::close() {
  if (!file_) {
    check(error_.empty(), error_);
    return;
  }
  const std::string tmp = path_ + ".tmp";
  int error = 0;
  const auto failed = [&error](bool bad) {
    if (bad && error == 0) error = errno != 0 ? errno : EIO;
  };
  errno = 0;
  failed(write_failed_);
  failed(std::fseek(file_, 0, SEEK_SET) != 0);
  write_header();
  failed(write_failed_);
  failed(std::fclose(file_) != 0);
  file_ = nullptr;
  if (error != 0) {
    std::remove(tmp.c_str());
    error_ = "writing " + path_ + " failed: " + std::strerror(error);
  } else {
    try {
      publish_file_durably(tmp, path_);
    } catch (const Error& e) {
      error_ = e.what();
    }
  }
  check(error_.empty(), error_);
}

}  // namespace omni::robot
