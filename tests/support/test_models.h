// The test models, listed once (as Drake's solvers/test/*_examples.h list
// their programs) so that every engine and every suite runs on all of them.
#pragma once

#include <string>
#include <vector>

#include "tests/support/test_support.h"

namespace diffeocert::testing {

struct TestModel {
  std::string name;  // test-name friendly
  std::string path;  // a .safetensors file, or "shear"
  bool piecewise_affine = true;
  bool large = false;  // paper size: too slow for the branch-and-bound engine in a unit test
};

// tv_small, tv_lognu, tv_uneven, tv_paper_size (../shared/testvectors), the
// shipped corridor model, and the paper's Example 1 shear map.
inline std::vector<TestModel> TestModels() {
  return {
      {"tv_small", TestVector("tv_small.safetensors")},
      {"tv_lognu", TestVector("tv_lognu.safetensors")},
      {"tv_uneven", TestVector("tv_uneven.safetensors")},
      {"tv_paper_size", TestVector("tv_paper_size.safetensors"), true, true},
      {"corridor", SourceDir() + "/models/corridor.safetensors"},
      {"shear", "shear", false},
  };
}

// The relu BiLipNets among them (the test vectors with expected outputs).
inline std::vector<std::string> TestVectorNames() { return {"tv_small", "tv_lognu", "tv_uneven", "tv_paper_size"}; }

}  // namespace diffeocert::testing
