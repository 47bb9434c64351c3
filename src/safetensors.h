// Reading and writing safetensors files (8-byte little-endian header length,
// JSON header, raw little-endian data). F32 and F64 tensors are supported;
// values are widened to double on load.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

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
  std::map<std::string, Tensor> tensors;            // name as stored
  std::map<std::string, std::string> metadata;      // "__metadata__"
};

// Limits that keep a hostile header from exhausting memory.
inline constexpr uint64_t kMaxSafetensorsHeaderBytes = 100u << 20;  // 100 MiB

// Throws Error(kNoInput) if the file cannot be opened, Error(kDataError) with
// "<path>: <what>[ (tensor <name>)]" for a truncated file, a header that is not
// JSON or too large, an unsupported dtype, offsets outside the data, or a
// non-finite value.
TensorFile ReadSafetensors(const std::string& path);
TensorFile ParseSafetensors(const std::string& bytes, const std::string& source);

// Writes atomically (temporary file + rename): nothing is left half-written.
// Tensors are stored as `dtype` ("F32" or "F64"), names sorted.
void WriteSafetensors(const std::string& path, const TensorFile& file,
                      const std::string& dtype = "F32");
std::string SerializeSafetensors(const TensorFile& file, const std::string& dtype = "F32");

// Writes `contents` to `path` atomically (temporary file in the same folder,
// then rename). Throws Error(kNoInput) if the folder is not writable.
void WriteFileAtomically(const std::string& path, const std::string& contents);
// Reads a whole file; throws Error(kNoInput) naming the path when missing.
std::string ReadFileToString(const std::string& path);
// Lower-case hex SHA-256 of a byte string (for certificates).
std::string Sha256Hex(const std::string& bytes);

}  // namespace diffeocert
