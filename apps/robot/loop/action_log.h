// The commanded actions of a run, as sent: actions.npy, float64 [n, 1 + dof] with column 0
// the loop time in seconds since the start and then the command. Rows stream into a stdio
// buffer allocated when the file opens (no allocation per row); close() fixes the header's
// row count. Float64, so two runs can be compared bit for bit (`cmp`, or numpy).
// Durable: the rows go to PATH.tmp, which close() flushes, fsyncs and renames to PATH; on a
// write error no file carries the final name and every later close() reports the error again.
#pragma once

#include <cstddef>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "core/clock.h"

namespace omni::robot {

class ActionLog {
 public:
  ActionLog() = default;  // disabled: append() does nothing
  ActionLog(const std::string& path, std::size_t dof);
  ~ActionLog();
  ActionLog(const ActionLog&) = delete;
  ActionLog& operator=(const ActionLog&) = delete;

  bool enabled() const { return file_ != nullptr; }
  const std::string& path() const { return path_; }
  std::size_t rows() const { return rows_; }

  void append(double time_s, std::span<const double> command);
  // Writes the final header and closes; throws omni::Error naming the file on a write error
  // (this call's or an earlier one's).
  void close();

 private:
  void write_header();

  std::string path_;
  std::size_t dof_ = 0;
  std::size_t rows_ = 0;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  std::vector<double> row_;
  bool write_failed_ = false;
  std::string error_;  // the write error close() found, reported by every later close()
};

}  // namespace omni::robot
