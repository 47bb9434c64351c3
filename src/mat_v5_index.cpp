#include <diffeocert/src/mat_v5_index.h>

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <memory>

#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>  // kMaxInputFileBytes

namespace diffeocert {
namespace {

// MAT v5 data types (the first word of a tag).
constexpr uint32_t kMiInt8 = 1, kMiInt32 = 5, kMiUint32 = 6, kMiMatrix = 14, kMiCompressed = 15;
constexpr size_t kHeaderBytes = 128;
// MATLAB's names have at most 63 characters and its arrays far fewer than
// 1024 dimensions; larger declarations are refused before anything is held.
constexpr uint32_t kMaxNameBytes = 4096;
constexpr uint32_t kMaxRank = 1024;

// Bytes per element of a numeric data type (miINT8 ... miUTF32); 0 otherwise.
uint64_t DataTypeBytes(uint32_t type) {
  switch (type) {
    case 1:
    case 2:
    case 16:
      return 1;  // miINT8, miUINT8, miUTF8
    case 3:
    case 4:
    case 17:
      return 2;  // miINT16, miUINT16, miUTF16
    case 5:
    case 6:
    case 7:
    case 18:
      return 4;  // miINT32, miUINT32, miSINGLE, miUTF32
    case 9:
    case 12:
    case 13:
      return 8;  // miDOUBLE, miINT64, miUINT64
    default:
      return 0;
  }
}

std::string RefusedClass(int class_id) {
  switch (class_id) {
    case 1:
      return "a cell array";
    case 2:
      return "a struct";
    case 3:
      return "an object";
    case 16:
      return "a function handle";
    case 17:
      return "a MATLAB object (opaque class)";
    default:
      return "of unknown class " + std::to_string(class_id);
  }
}

// The bytes of one array, read in order: the file's own bytes, or what a
// compressed element inflates to.
class Source {
 public:
  virtual ~Source() = default;
  // False if the bytes end first (or cannot be inflated: Problem()).
  virtual bool Read(unsigned char* out, size_t n) = 0;
  virtual bool Skip(uint64_t n) = 0;
  virtual std::string Problem() const { return ""; }
};

class SpanSource final : public Source {
 public:
  SpanSource(const unsigned char* p, uint64_t n) : p_(p), left_(n) {}
  bool Read(unsigned char* out, size_t n) override {
    if (n > left_) return false;
    std::memcpy(out, p_, n);
    return Skip(n);
  }
  bool Skip(uint64_t n) override {
    if (n > left_) return false;
    p_ += n;
    left_ -= n;
    return true;
  }

 private:
  const unsigned char* p_;
  uint64_t left_;
};

// Inflates a compressed element on demand; Skip inflates into a scratch
// buffer, so a declared size is checked against real bytes in constant memory.
class InflateSource final : public Source {
 public:
  InflateSource(const unsigned char* p, uint32_t n, uint64_t* inflated_total) : inflated_total_(inflated_total) {
    started_ = inflateInit(&z_) == Z_OK;
    z_.next_in = const_cast<Bytef*>(p);
    z_.avail_in = n;
  }
  ~InflateSource() override {
    if (started_) inflateEnd(&z_);
  }
  InflateSource(const InflateSource&) = delete;
  InflateSource& operator=(const InflateSource&) = delete;

  bool Read(unsigned char* out, size_t n) override {
    if (!started_) {
      problem_ = "zlib could not start";
      return false;
    }
    while (n > 0) {
      if (ended_) return false;
      const uInt chunk = static_cast<uInt>(std::min<size_t>(n, 1 << 20));
      z_.next_out = out;
      z_.avail_out = chunk;
      const int rc = inflate(&z_, Z_NO_FLUSH);
      const size_t got = chunk - z_.avail_out;
      out += got;
      n -= got;
      *inflated_total_ += got;
      if (*inflated_total_ > kMaxInputFileBytes) {
        problem_ = "its compressed variables inflate to more than " + std::to_string(kMaxInputFileBytes) + " bytes";
        return false;
      }
      if (rc == Z_STREAM_END) {
        ended_ = true;
      } else if (rc != Z_OK) {
        // Z_BUF_ERROR: no input left before the stream's end (truncated).
        problem_ =
            rc == Z_BUF_ERROR ? "" : std::string("corrupt compressed data (zlib: ") + (z_.msg ? z_.msg : "error") + ")";
        return false;
      }
    }
    return true;
  }
  bool Skip(uint64_t n) override {
    unsigned char scratch[16384];
    while (n > 0) {
      const size_t k = static_cast<size_t>(std::min<uint64_t>(n, sizeof(scratch)));
      if (!Read(scratch, k)) return false;
      n -= k;
    }
    return true;
  }
  std::string Problem() const override { return problem_; }

 private:
  z_stream z_{};
  bool started_ = false;
  bool ended_ = false;
  uint64_t* inflated_total_;
  std::string problem_;
};

class Indexer {
 public:
  Indexer(const std::string& bytes, const std::string& path) : bytes_(bytes), path_(path) {}

  std::vector<MatVariable> Run() {
    const auto* b = reinterpret_cast<const unsigned char*>(bytes_.data());
    if (bytes_.size() < kHeaderBytes)
      ThrowDataError(path_ + ": not a MATLAB v5 .mat file (shorter than its 128-byte header)");
    // Bytes 126-127 are "IM" as written by a little-endian machine, "MI" by a big-endian one.
    if (b[126] == 'I' && b[127] == 'M') {
      big_endian_ = false;
    } else if (b[126] == 'M' && b[127] == 'I') {
      big_endian_ = true;
    } else {
      ThrowDataError(path_ +
                     ": not a MATLAB v5 .mat file (no endian indicator at byte 126; MATLAB v4 files are not read)");
    }
    const unsigned version = big_endian_ ? (b[124] << 8 | b[125]) : (b[125] << 8 | b[124]);
    if (version == 0x0200)
      ThrowDataError(path_ + ": MATLAB v7.3 (HDF5) .mat files are not read; save the data with save(..., '-v7')");
    if (version != 0x0100)
      ThrowDataError(path_ + ": not a MATLAB v5 .mat file (header version " + std::to_string(version) + ")");

    std::vector<MatVariable> vars;
    uint64_t pos = kHeaderBytes;
    while (pos < bytes_.size()) {
      MatVariable v;
      v.offset = pos;
      name_.clear();
      const uint64_t left = bytes_.size() - pos;
      if (left < 8) Fail(v, "truncated tag (" + std::to_string(left) + " bytes)");
      const uint32_t type = U32(b + pos), size = U32(b + pos + 4);
      if (size > left - 8)
        Fail(v, "its tag declares " + std::to_string(size) + " bytes, the file has " + std::to_string(left - 8) +
                    " after it");
      if (type == kMiMatrix) {
        SpanSource in(b + pos + 8, size);
        ReadArray(&in, size, &v);
      } else if (type == kMiCompressed) {
        v.compressed = true;
        InflateSource in(b + pos + 8, size, &inflated_);
        unsigned char tag[8];
        left_ = 8;
        Need(&in, tag, 8, v, "the compressed array's tag");
        if (U32(tag) != kMiMatrix) Fail(v, "the compressed element does not hold an array (miMATRIX)");
        ReadArray(&in, U32(tag + 4), &v);
      } else {
        Fail(v, "element type " + std::to_string(type) + " is not an array (miMATRIX or miCOMPRESSED)");
      }
      pos += 8 + uint64_t{size};
      vars.push_back(std::move(v));
    }
    return vars;
  }

 private:
  uint32_t U32(const unsigned char* p) const {
    return big_endian_ ? (uint32_t{p[0]} << 24 | uint32_t{p[1]} << 16 | uint32_t{p[2]} << 8 | p[3])
                       : (uint32_t{p[3]} << 24 | uint32_t{p[2]} << 16 | uint32_t{p[1]} << 8 | p[0]);
  }

  [[noreturn]] void Fail(const MatVariable& v, const std::string& what) const {
    const std::string who = name_.empty()
                                ? "the array at byte " + std::to_string(v.offset)
                                : "variable " + Printable(name_) + " (at byte " + std::to_string(v.offset) + ")";
    ThrowDataError(path_ + ": " + who + ": " + what);
  }

  // Reads n bytes of the array's `left` remaining ones.
  void Need(Source* in, unsigned char* out, size_t n, const MatVariable& v, const std::string& what) {
    if (n > left_) Fail(v, what + " runs past the end of the array");
    if (!in->Read(out, n)) Ends(in, v, what);
    left_ -= n;
  }
  void Pass(Source* in, uint64_t n, const MatVariable& v, const std::string& what) {
    if (n > left_)
      Fail(v, what + " declares " + std::to_string(n) + " bytes, the array has " + std::to_string(left_) + " left");
    if (!in->Skip(n)) Ends(in, v, what);
    left_ -= n;
  }
  [[noreturn]] void Ends(Source* in, const MatVariable& v, const std::string& what) {
    const std::string problem = in->Problem();
    Fail(v, problem.empty() ? "its bytes end inside " + what : problem);
  }

  // Reads an element's tag: the long form (type, byte count) or the small
  // form (count and type in one word, up to 4 bytes of data in the next).
  // Returns the data's byte count; *inline_data is set for the small form.
  uint32_t Tag(Source* in, const MatVariable& v, const std::string& what, uint32_t* type, unsigned char* inline_data,
               bool* small) {
    unsigned char tag[8];
    Need(in, tag, 8, v, what);
    const uint32_t word = U32(tag);
    *small = (word >> 16) != 0;
    if (*small) {
      *type = word & 0xffff;
      std::memcpy(inline_data, tag + 4, 4);
      const uint32_t n = word >> 16;
      if (n > 4) Fail(v, what + ": a small element of " + std::to_string(n) + " bytes (at most 4)");
      return n;
    }
    *type = word;
    return U32(tag + 4);
  }

  static uint64_t Padding(uint64_t n) { return (8 - n % 8) % 8; }

  void ReadArray(Source* in, uint32_t size, MatVariable* v) {
    left_ = size;
    // Array flags: miUINT32 (libmatio also takes miINT32), 8 bytes; the class in the low byte.
    unsigned char flags[16];
    Need(in, flags, 16, *v, "the array flags");
    const uint32_t flags_type = U32(flags);
    if ((flags_type != kMiUint32 && flags_type != kMiInt32) || U32(flags + 4) != 8) Fail(*v, "malformed array flags");
    const uint32_t word = U32(flags + 8);
    v->class_id = static_cast<int>(word & 0xff);
    v->complex = (word & 0x0800) != 0;
    if (v->class_id == 17) Fail(*v, "is " + RefusedClass(17) + ": a labelled data set holds numeric arrays only");

    // Dimensions: miINT32, rank * 4 bytes, padded to 8.
    unsigned char tag[8];
    Need(in, tag, 8, *v, "the dimensions tag");
    const uint32_t dims_bytes = U32(tag + 4);
    if (U32(tag) != kMiInt32 || dims_bytes % 4 != 0 || dims_bytes < 8)
      Fail(*v, "malformed dimensions (expected at least two 32-bit integers)");
    if (dims_bytes / 4 > kMaxRank)
      Fail(*v, "declares " + std::to_string(dims_bytes / 4) + " dimensions (at most " + std::to_string(kMaxRank) + ")");
    if (dims_bytes > left_)
      Fail(*v, "its dimensions declare " + std::to_string(dims_bytes) + " bytes, the array has " +
                   std::to_string(left_) + " left");
    v->elements = 1;
    bool overflow = false;
    for (uint32_t i = 0; i < dims_bytes / 4; ++i) {
      unsigned char d[4];
      Need(in, d, 4, *v, "the dimensions");
      v->dims.push_back(U32(d));
      const uint64_t n = U32(d);
      if (n != 0 && v->elements > UINT64_MAX / n) overflow = true;
      v->elements *= n;
    }
    Pass(in, Padding(dims_bytes), *v, "the dimensions' padding");

    // Name: miINT8, long or small form; libmatio compares it up to its first NUL.
    uint32_t name_type = 0;
    unsigned char inline_name[4];
    bool small = false;
    const uint32_t name_bytes = Tag(in, *v, "the name tag", &name_type, inline_name, &small);
    if (name_type != kMiInt8) Fail(*v, "malformed name tag (type " + std::to_string(name_type) + ", expected miINT8)");
    std::string name;
    if (small) {
      name.assign(reinterpret_cast<const char*>(inline_name), name_bytes);
    } else {
      if (name_bytes > kMaxNameBytes)
        Fail(*v, "declares a " + std::to_string(name_bytes) + "-byte name (at most " + std::to_string(kMaxNameBytes) +
                     "; the array has " + std::to_string(left_) + " bytes left)");
      name.resize(name_bytes);
      Need(in, reinterpret_cast<unsigned char*>(&name[0]), name_bytes, *v, "the name");
      Pass(in, Padding(name_bytes), *v, "the name's padding");
    }
    name.resize(std::strlen(name.c_str()));
    name_ = name;
    v->name = name;
    if (overflow) Fail(*v, "its dimensions multiply to more than 2^64 elements");

    if (v->class_id == MatVariable::kSparse) return;  // libmatio reads a sparse matrix's data only on request
    if (!(v->class_id == MatVariable::kChar || v->IsNumeric()))
      Fail(*v, "is " + RefusedClass(v->class_id) + ": a labelled data set holds numeric arrays only");
    if (v->elements == 0 && left_ == 0) return;  // an empty array may end without its data elements
    // The real part, then the imaginary one: each must hold `elements` values.
    for (int part = 0; part < (v->complex ? 2 : 1); ++part) {
      const std::string what = part == 0 ? "the data" : "the imaginary part";
      uint32_t type = 0;
      unsigned char inline_data[4];
      const uint32_t n = Tag(in, *v, what + "'s tag", &type, inline_data, &small);
      const uint64_t each = DataTypeBytes(type);
      if (each == 0) Fail(*v, what + " has type " + std::to_string(type) + ", not a numeric type");
      if (v->elements > n / each)
        Fail(*v, "declares " + std::to_string(v->elements) + " elements, " + what + " holds " + std::to_string(n) +
                     " bytes of " + std::to_string(each) + "-byte values");
      if (!small) {
        Pass(in, n, *v, what);
        // The last element may end the array without its padding.
        Pass(in, std::min<uint64_t>(Padding(n), left_), *v, what + "'s padding");
      }
    }
  }

  const std::string& bytes_;
  const std::string& path_;
  bool big_endian_ = false;
  uint64_t left_ = 0;      // bytes of the current array not yet read
  uint64_t inflated_ = 0;  // bytes inflated from every compressed variable so far
  std::string name_;       // of the current array, once read
};

}  // namespace

std::vector<MatVariable> IndexMatV5(const std::string& bytes, const std::string& path) {
  return Indexer(bytes, path).Run();
}

}  // namespace diffeocert
