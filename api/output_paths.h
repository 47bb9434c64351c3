// Output files checked against the inputs before any work, for every job
// that writes files named by its caller (train; the CLI's commands).
#pragma once

#include <string>
#include <vector>

namespace diffeocert::api {

// A file named by the caller: the flag (or field) and the path.
struct NamedPath {
  std::string flag, path;
};
// Refuses (Error(kUsage)) an output that is the same file as an input
// (device and inode, links followed): `--json model.safetensors` must not
// overwrite the model; and two outputs that are one file (IsSameFile: also
// two spellings of a path that does not exist yet), which would lose one.
// Empty paths, "-" and built-in names are skipped.
void CheckOutputsAreNotInputs(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs);

}  // namespace diffeocert::api
