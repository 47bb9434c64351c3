// The top-level variables of a MATLAB v5 .mat file (what MATLAB's -v6 and -v7
// options write), found and checked before libmatio reads the file.
//
// libmatio allocates what a file declares (a variable name's length, the rank,
// the element count times the class size, a cell's or struct's element count)
// before it reads the bytes: a 326-byte file made it ask for 2.8 GB. The index
// walks the same tags and checks that every declared size fits in the bytes
// that hold it (a compressed variable's in the bytes it inflates to, counted
// by streaming through them in constant memory), so what libmatio then
// allocates is bounded by what the file really holds. Variables that libmatio
// reads recursively (cell, struct, object, function handle) and MATLAB objects
// (opaque) are refused: a labelled data set holds numeric arrays only.
// MATLAB v7.3 (HDF5) and v4 files are refused with a message that says so.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace diffeocert {

struct MatVariable {
  // MATLAB's class numbers (mxClassID), as in the file's array flags.
  enum Class : int { kChar = 4, kSparse = 5, kDouble = 6, kUint64 = 15 };
  std::string name;  // up to the first NUL, as libmatio compares it; may be empty
  int class_id = 0;  // kChar, kSparse or kDouble..kUint64 (every other class is refused)
  bool complex = false;
  bool compressed = false;
  std::vector<uint32_t> dims;
  uint64_t elements = 0;  // product of dims
  uint64_t offset = 0;    // byte offset of the variable's tag in the file

  bool IsNumeric() const { return class_id >= kDouble && class_id <= kUint64; }
};

// The variables of `bytes` (a whole file) in file order. Throws
// Error(kDataError) with one line naming `path`, the variable (or the byte
// offset of an array whose name is not yet known) and what is wrong.
std::vector<MatVariable> IndexMatV5(const std::string& bytes, const std::string& path);

}  // namespace diffeocert
