// Point batches from files: JSON with key "points" ([[x, y], ...], as in the
// test vectors) or CSV rows "x,y" (an optional header line); "-" reads stdin.
#pragma once

#include <string>

#include <diffeocert/src/map.h>

namespace diffeocert {

// Throws Error(kNoInput) for a missing file, Error(kDataError)
// "<source>: line 3: ..." / "<source>: points[4]: ..." for malformed input.
PointBatch ReadPoints(const std::string& path, int dim);
PointBatch ParsePoints(const std::string& text, const std::string& source, int dim);

}  // namespace diffeocert
