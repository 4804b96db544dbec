// Output files that are never left half written: the text goes to PATH.tmp, is flushed and
// fsynced, then renamed to PATH. Throws omni::Error naming the file on any failure.
#pragma once

#include <string>

namespace omni::robot {

void write_file_durably(const std::string& path, const std::string& text);

}  // namespace omni::robot
