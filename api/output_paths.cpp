// Output files against inputs (api/output_paths.h).
#include <diffeocert/api/output_paths.h>

#include <filesystem>

#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>

namespace diffeocert::api {

void CheckOutputsAreNotInputs(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs) {
  auto skip = [](const std::string& p) { return p.empty() || p == "-" || p == "shear" || p == "corridor"; };
  for (size_t i = 0; i < outputs.size(); ++i) {
    const NamedPath& out = outputs[i];
    if (skip(out.path)) continue;
    for (const NamedPath& in : inputs) {
      if (skip(in.path)) continue;
      if (IdentifyFile(out.path) && IsSameFile(out.path, in.path))
        ThrowUsageError(out.flag + " " + out.path + " is the same file as the input " + in.flag + " " + in.path +
                        "; refusing to overwrite an input");
    }
    // A device (/dev/null) may take several outputs; a file keeps only the last.
    std::error_code ec;
    if (std::filesystem::exists(out.path, ec) && !std::filesystem::is_regular_file(out.path, ec)) continue;
    for (size_t k = 0; k < i; ++k)
      if (!skip(outputs[k].path) && IsSameFile(out.path, outputs[k].path))
        ThrowUsageError(out.flag + " " + out.path + " is the same file as the output " + outputs[k].flag + " " +
                        outputs[k].path + "; give each output its own file");
  }
}

}  // namespace diffeocert::api
