// Reading and writing safetensors files (8-byte little-endian header length,
// JSON header, raw little-endian data). F32 and F64 tensors are supported;
// values are widened to double on load.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <diffeocert/src/file_io.h>  // ReadFileToString, WriteFileAtomically

namespace diffeocert {

struct Tensor {
  std::vector<int64_t> shape;  // row-major (C order), as in the file
  std::vector<double> values;  // size == product(shape)
  std::string dtype;           // "F32" or "F64" (as stored)

  int64_t size() const;
  int64_t rows() const { return shape.empty() ? 1 : shape[0]; }
  int64_t cols() const;  // product of the trailing dimensions (1 for vectors)
};

struct TensorFile {
  std::map<std::string, Tensor> tensors;        // name as stored
  std::map<std::string, std::string> metadata;  // "__metadata__"
  std::string sha256;  // of the bytes read (the whole file: the format allows no trailing bytes)
};

// Limits that keep a hostile header from exhausting memory.
inline constexpr uint64_t kMaxSafetensorsHeaderBytes = 100u << 20;  // 100 MiB

// Throws Error(kNoInput) if the file cannot be opened or is not a regular
// file, Error(kDataError) with "<path>: [tensor <name>: ]<what>" for a
// truncated file, a header that is not JSON or too large, duplicate names, an
// unsupported dtype, offsets outside the data, overlapping, with gaps between
// them or trailing bytes after them (the format allows neither), or a
// non-finite value. ReadSafetensors reads the 8-byte length and the header
// first and checks them before it reads the tensors' bytes.
// `check_name`, if given, sees every tensor name of the header before any
// tensor's bytes are read (a loader refuses a 200 MB stray tensor from its name).
TensorFile ReadSafetensors(const std::string& path,
                           const std::function<void(const std::string& name)>& check_name = nullptr);
TensorFile ParseSafetensors(const std::string& bytes, const std::string& source);

// Writes atomically (temporary file + rename): nothing is left half-written.
// Tensors are stored as `dtype` ("F32" or "F64"), names sorted.
void WriteSafetensors(const std::string& path, const TensorFile& file, const std::string& dtype = "F32");
std::string SerializeSafetensors(const TensorFile& file, const std::string& dtype = "F32");

}  // namespace diffeocert
