#include <diffeocert/src/safetensors.h>

#include <tbb/parallel_invoke.h>

#include <Eigen/Core>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include <diffeocert/src/error.h>
#include <diffeocert/src/sha256.h>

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

namespace {

// One tensor's header entry, checked against the data section's size.
struct Entry {
  std::string name;
  std::string dtype;
  std::vector<int64_t> shape;
  int64_t count = 0;
  int bytes_per = 0;
  uint64_t begin = 0, end = 0;
};

struct Header {
  std::map<std::string, std::string> metadata;
  std::vector<Entry> entries;  // sorted by offset
};

// Nesting deeper than any safetensors header has is refused before it can
// cost stack or time.
constexpr int kMaxHeaderNesting = 16;

// Parses the JSON header with a callback that rejects duplicate keys (a
// plain parse keeps the last one silently) and deep nesting.
nlohmann::json ParseHeaderJson(const std::string& text, const std::string& source) {
  std::vector<std::set<std::string>> keys;  // one set per open object
  int depth = 0;
  const nlohmann::json::parser_callback_t check = [&](int, nlohmann::json::parse_event_t event,
                                                      nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    switch (event) {
      case E::object_start:
        keys.emplace_back();
        [[fallthrough]];
      case E::array_start:
        if (++depth > kMaxHeaderNesting)
          ThrowDataError(source + ": safetensors header nested deeper than " + std::to_string(kMaxHeaderNesting) +
                         " levels");
        break;
      case E::object_end:
        keys.pop_back();
        [[fallthrough]];
      case E::array_end:
        --depth;
        break;
      case E::key:
        if (!keys.empty() && !keys.back().insert(parsed.get<std::string>()).second)
          ThrowDataError(source + ": safetensors header has the name \"" + parsed.get<std::string>() +
                         "\" twice (the format forbids duplicate names)");
        break;
      case E::value:
        break;
    }
    return true;
  };
  try {
    return nlohmann::json::parse(text, check);
  } catch (const nlohmann::json::exception& e) {
    ThrowDataError(source + ": safetensors header is not valid JSON (" + std::string(e.what()).substr(0, 120) + ")");
  }
}

// Checks every entry and that the tensors tile the data section exactly:
// no overlaps, no gaps, no trailing bytes (the format allows none of them).
Header ParseHeader(const std::string& text, uint64_t data_size, const std::string& source) {
  const nlohmann::json header = ParseHeaderJson(text, source);
  if (!header.is_object()) ThrowDataError(source + ": safetensors header is not a JSON object");
  Header out;
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string& name = it.key();
    const nlohmann::json& entry = it.value();
    if (name == "__metadata__") {
      if (!entry.is_object()) ThrowDataError(source + ": __metadata__ is not an object");
      for (auto m = entry.begin(); m != entry.end(); ++m) {
        if (!m.value().is_string()) ThrowDataError(source + ": __metadata__ key " + m.key() + " is not a string");
        out.metadata[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    const std::string where = source + ": tensor " + name;
    if (!entry.is_object() || !entry.contains("dtype") || !entry.contains("shape") || !entry.contains("data_offsets"))
      ThrowDataError(where + ": header entry needs dtype, shape and data_offsets");
    if (!entry["dtype"].is_string()) ThrowDataError(where + ": dtype is not a string");
    Entry t;
    t.name = name;
    t.dtype = entry["dtype"].get<std::string>();
    t.bytes_per = DtypeBytes(t.dtype);
    if (t.bytes_per == 0) ThrowDataError(where + ": unsupported dtype " + t.dtype + " (F32 and F64 are supported)");
    const auto& shape = entry["shape"];
    if (!shape.is_array()) ThrowDataError(where + ": shape is not an array");
    t.count = 1;
    for (const auto& d : shape) {
      if (!d.is_number_integer() || d.get<int64_t>() < 0 || d.get<int64_t>() > (int64_t{1} << 31))
        ThrowDataError(where + ": shape has an invalid dimension");
      t.shape.push_back(d.get<int64_t>());
      t.count *= t.shape.back();
      if (t.count > (int64_t{1} << 34)) ThrowDataError(where + ": tensor too large");
    }
    const auto& off = entry["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned())
      ThrowDataError(where + ": data_offsets must be two non-negative integers");
    t.begin = off[0].get<uint64_t>();
    t.end = off[1].get<uint64_t>();
    const std::string range = "data_offsets [" + std::to_string(t.begin) + ", " + std::to_string(t.end) + "]";
    if (t.begin > t.end) ThrowDataError(where + ": " + range + " end before they begin");
    if (t.end > data_size)
      ThrowDataError(where + ": " + range + " outside the data (" + std::to_string(data_size) +
                     " bytes; file truncated?)");
    if (t.end - t.begin != static_cast<uint64_t>(t.count) * t.bytes_per)
      ThrowDataError(where + ": data size " + std::to_string(t.end - t.begin) + " bytes does not match shape (" +
                     std::to_string(t.count * t.bytes_per) + ")");
    out.entries.push_back(std::move(t));
  }
  std::sort(out.entries.begin(), out.entries.end(),
            [](const Entry& a, const Entry& b) { return a.begin != b.begin ? a.begin < b.begin : a.end < b.end; });
  uint64_t expected = 0;
  const Entry* previous = nullptr;
  for (const Entry& t : out.entries) {
    if (t.begin < expected)
      ThrowDataError(source + ": tensor " + t.name + ": data_offsets [" + std::to_string(t.begin) + ", " +
                     std::to_string(t.end) + "] overlap tensor " + previous->name);
    if (t.begin > expected)
      ThrowDataError(source + ": tensor " + t.name + ": gap of " + std::to_string(t.begin - expected) +
                     " bytes before its data (the format allows none)");
    expected = t.end;
    previous = &t;
  }
  if (expected != data_size)
    ThrowDataError(source + ": " + std::to_string(data_size - expected) +
                   " trailing bytes after the last tensor (the format allows none)");
  return out;
}

TensorFile Decode(Header header, const char* data, const std::string& source) {
  TensorFile file;
  file.metadata = std::move(header.metadata);
  for (Entry& e : header.entries) {
    Tensor t;
    t.dtype = e.dtype;
    t.shape = std::move(e.shape);
    t.values.resize(static_cast<size_t>(e.count));
    const char* p = data + e.begin;
    double* out = t.values.data();
    // Widen first (a branch-free loop the compiler vectorizes), then one
    // finiteness pass; the offending index is looked up only on failure.
    if (e.bytes_per == 4) {
      for (int64_t i = 0; i < e.count; ++i) {
        float f;
        std::memcpy(&f, p + 4 * i, 4);  // little-endian host (x86_64, aarch64)
        out[i] = f;
      }
    } else if (e.count > 0) {
      std::memcpy(out, p, static_cast<size_t>(8 * e.count));
    }
    if (!Eigen::Map<const Eigen::ArrayXd>(out, static_cast<Eigen::Index>(e.count)).allFinite()) {
      for (int64_t i = 0; i < e.count; ++i)
        if (!std::isfinite(out[i]))
          ThrowDataError(source + ": tensor " + e.name + ": non-finite value " + std::to_string(out[i]) +
                         " at flat index " + std::to_string(i));
    }
    file.tensors.emplace(e.name, std::move(t));
  }
  return file;
}

uint64_t CheckedHeaderLength(const char* first8, uint64_t file_size, const std::string& source) {
  const uint64_t header_len = ReadLittleEndian64(first8);
  if (header_len > kMaxSafetensorsHeaderBytes)
    ThrowDataError(source + ": safetensors header too large (" + std::to_string(header_len) + " bytes, limit " +
                   std::to_string(kMaxSafetensorsHeaderBytes) + ")");
  if (header_len > file_size - 8)
    ThrowDataError(source + ": truncated safetensors file (header says " + std::to_string(header_len) +
                   " header bytes, file has " + std::to_string(file_size - 8) + ")");
  return header_len;
}

[[noreturn]] void ThrowTooShort(uint64_t size, const std::string& source) {
  ThrowDataError(source + ": truncated safetensors file (" + std::to_string(size) +
                 " bytes, need at least 8 for the header length)");
}

std::string Sha256Of(const std::vector<const std::string*>& parts) {
  Sha256 h;
  for (const std::string* p : parts) h.Update(*p);
  return h.HexDigest();
}

}  // namespace

TensorFile ParseSafetensors(const std::string& bytes, const std::string& source) {
  if (bytes.size() < 8) ThrowTooShort(bytes.size(), source);
  const uint64_t header_len = CheckedHeaderLength(bytes.data(), bytes.size(), source);
  Header header = ParseHeader(bytes.substr(8, header_len), bytes.size() - 8 - header_len, source);
  TensorFile file = Decode(std::move(header), bytes.data() + 8 + header_len, source);
  file.sha256 = Sha256Hex(bytes);
  return file;
}

TensorFile ReadSafetensors(const std::string& path, const std::function<void(const std::string& name)>& check_name) {
  const InputFile in(path);
  const uint64_t size = in.size();
  if (size < 8) ThrowTooShort(size, path);
  const std::string length = in.Read(0, 8);
  const uint64_t header_len = CheckedHeaderLength(length.data(), size, path);
  const std::string text = in.Read(8, header_len);
  const uint64_t data_size = size - 8 - header_len;
  Header header = ParseHeader(text, data_size, path);
  if (check_name)
    for (const Entry& e : header.entries) check_name(e.name);
  // Only now, with every offset checked against the size, the tensors' bytes.
  const std::string data = in.Read(8 + header_len, data_size);
  // The hash (about half the time of a read) beside the decoding, on two threads.
  TensorFile file;
  std::string sha256;
  tbb::parallel_invoke([&] { file = Decode(std::move(header), data.data(), path); },
                       [&] {
                         sha256 = Sha256Of({&length, &text, &data});
                       });
  file.sha256 = std::move(sha256);
  return file;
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
