#include "src/safetensors.h"

#include <openssl/evp.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "src/error.h"

namespace diffeocert {

int64_t Tensor::size() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

int64_t Tensor::cols() const {
  int64_t n = 1;
  for (size_t i = 1; i < shape.size(); ++i) n *= shape[i];
  return n;
}

std::string ReadFileToString(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowNoInput(path + ": cannot open file (" + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) ThrowNoInput(path + ": cannot write file (" + std::strerror(errno) + ")");
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      ThrowNoInput(path + ": write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    ThrowNoInput(path + ": cannot rename temporary file (" + std::strerror(errno) + ")");
  }
}

std::string Sha256Hex(const std::string& bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr) != 1)
    ThrowInternal("SHA-256 failed");
  static const char* kHex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < length; ++i) {
    out.push_back(kHex[digest[i] >> 4]);
    out.push_back(kHex[digest[i] & 15]);
  }
  return out;
}

namespace {

uint64_t ReadLittleEndian64(const char* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

int DtypeBytes(const std::string& dtype) {
  if (dtype == "F32") return 4;
  if (dtype == "F64") return 8;
  return 0;
}

}  // namespace

TensorFile ParseSafetensors(const std::string& bytes, const std::string& source) {
  if (bytes.size() < 8)
    ThrowDataError(source + ": truncated safetensors file (" + std::to_string(bytes.size()) +
                   " bytes, need at least 8 for the header length)");
  const uint64_t header_len = ReadLittleEndian64(bytes.data());
  if (header_len > kMaxSafetensorsHeaderBytes)
    ThrowDataError(source + ": safetensors header too large (" + std::to_string(header_len) +
                   " bytes, limit " + std::to_string(kMaxSafetensorsHeaderBytes) + ")");
  if (8 + header_len > bytes.size())
    ThrowDataError(source + ": truncated safetensors file (header says " +
                   std::to_string(header_len) + " header bytes, file has " +
                   std::to_string(bytes.size() - 8) + ")");
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + 8 + header_len);
  } catch (const nlohmann::json::exception& e) {
    ThrowDataError(source + ": safetensors header is not valid JSON (" +
                   std::string(e.what()).substr(0, 120) + ")");
  }
  if (!header.is_object()) ThrowDataError(source + ": safetensors header is not a JSON object");
  const uint64_t data_begin = 8 + header_len;
  const uint64_t data_size = bytes.size() - data_begin;

  TensorFile file;
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string& name = it.key();
    const nlohmann::json& entry = it.value();
    if (name == "__metadata__") {
      if (!entry.is_object()) ThrowDataError(source + ": __metadata__ is not an object");
      for (auto m = entry.begin(); m != entry.end(); ++m) {
        if (!m.value().is_string())
          ThrowDataError(source + ": __metadata__ key " + m.key() + " is not a string");
        file.metadata[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    const std::string where = source + ": tensor " + name;
    if (!entry.is_object() || !entry.contains("dtype") || !entry.contains("shape") ||
        !entry.contains("data_offsets"))
      ThrowDataError(where + ": header entry needs dtype, shape and data_offsets");
    if (!entry["dtype"].is_string()) ThrowDataError(where + ": dtype is not a string");
    Tensor t;
    t.dtype = entry["dtype"].get<std::string>();
    const int bytes_per = DtypeBytes(t.dtype);
    if (bytes_per == 0)
      ThrowDataError(where + ": unsupported dtype " + t.dtype + " (F32 and F64 are supported)");
    const auto& shape = entry["shape"];
    if (!shape.is_array()) ThrowDataError(where + ": shape is not an array");
    int64_t count = 1;
    for (const auto& d : shape) {
      if (!d.is_number_integer() || d.get<int64_t>() < 0 || d.get<int64_t>() > (int64_t{1} << 31))
        ThrowDataError(where + ": shape has an invalid dimension");
      t.shape.push_back(d.get<int64_t>());
      count *= t.shape.back();
      if (count > (int64_t{1} << 34)) ThrowDataError(where + ": tensor too large");
    }
    const auto& off = entry["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() ||
        !off[1].is_number_unsigned())
      ThrowDataError(where + ": data_offsets must be two non-negative integers");
    const uint64_t begin = off[0].get<uint64_t>(), end = off[1].get<uint64_t>();
    if (begin > end || end > data_size)
      ThrowDataError(where + ": data_offsets [" + std::to_string(begin) + ", " +
                     std::to_string(end) + "] outside the data (" + std::to_string(data_size) +
                     " bytes; file truncated?)");
    if (end - begin != static_cast<uint64_t>(count) * bytes_per)
      ThrowDataError(where + ": data size " + std::to_string(end - begin) +
                     " bytes does not match shape (" + std::to_string(count * bytes_per) + ")");
    t.values.resize(count);
    const char* p = bytes.data() + data_begin + begin;
    for (int64_t i = 0; i < count; ++i) {
      double v;
      if (bytes_per == 4) {
        float f;
        std::memcpy(&f, p + 4 * i, 4);  // little-endian host (x86_64, aarch64)
        v = f;
      } else {
        std::memcpy(&v, p + 8 * i, 8);
      }
      if (!std::isfinite(v))
        ThrowDataError(where + ": non-finite value " + std::to_string(v) + " at flat index " +
                       std::to_string(i));
      t.values[i] = v;
    }
    file.tensors.emplace(name, std::move(t));
  }
  return file;
}

TensorFile ReadSafetensors(const std::string& path) {
  return ParseSafetensors(ReadFileToString(path), path);
}

std::string SerializeSafetensors(const TensorFile& file, const std::string& dtype) {
  const int bytes_per = DtypeBytes(dtype);
  if (bytes_per == 0) ThrowUsageError("unsupported safetensors dtype " + dtype);
  nlohmann::json header = nlohmann::json::object();
  if (!file.metadata.empty()) header["__metadata__"] = file.metadata;
  std::string data;
  for (const auto& [name, t] : file.tensors) {  // std::map: names sorted
    const uint64_t begin = data.size();
    for (double v : t.values) {
      if (bytes_per == 4) {
        const float f = static_cast<float>(v);
        data.append(reinterpret_cast<const char*>(&f), 4);
      } else {
        data.append(reinterpret_cast<const char*>(&v), 8);
      }
    }
    header[name] = {{"dtype", dtype}, {"shape", t.shape}, {"data_offsets", {begin, data.size()}}};
  }
  std::string text = header.dump();
  while ((8 + text.size()) % 8 != 0) text.push_back(' ');  // align data as the format suggests
  std::string out(8, '\0');
  uint64_t n = text.size();
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((n >> (8 * i)) & 0xff);
  return out + text + data;
}

void WriteSafetensors(const std::string& path, const TensorFile& file, const std::string& dtype) {
  WriteFileAtomically(path, SerializeSafetensors(file, dtype));
}

}  // namespace diffeocert
