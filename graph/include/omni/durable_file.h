// Output files that are never left half written: the bytes go to PATH.tmp, are flushed and
// fsynced, then renamed to PATH. Every file the tools write goes through here: whole
// (write_file_durably) or, when the file is streamed by its own writer (actions.npy, HDF5
// episodes, the annotated video), written to PATH.tmp first and published at the end.
// Both throw omni::Error naming the file and the reason (a full disk, a folder that
// disappeared, ...) and leave neither file behind.
#pragma once

#include <string>
#include <string_view>

namespace omni {

void write_file_durably(const std::string& path, std::string_view bytes);

// `written` (PATH.tmp, or another name in the same folder where the writer insists on the
// extension), complete and closed by its writer: fsynced, then renamed to `path`.
void publish_file_durably(const std::string& written, const std::string& path);

}  // namespace omni
