// A share of a safe set's boundary edges (and of the local constants' tiles,
// verify/region_enumeration.h), for work split over processes (`certify
// --shard K/N`): shard `index` of `count` (1-based) takes the items i with
// i % count == index - 1. Round robin spreads neighbouring edges (tiles), which
// cost about the same, over the shards.
#pragma once

#include <string>

namespace diffeocert::verify {

struct EdgeShard {
  int index = 1;
  int count = 1;
  bool Contains(int edge) const { return edge % count == index - 1; }
  bool whole() const { return count == 1; }
  // How many of the items 0..total-1 this shard takes.
  long long ItemsOf(long long total) const { return index - 1 >= total ? 0 : (total - index) / count + 1; }
  // The position of item i (one of this shard's) among them.
  long long PositionOf(long long item) const { return item / count; }
  bool IsValid(std::string* error) const {  // false with a one-line message naming the fields
    if (count >= 1 && index >= 1 && index <= count) return true;
    if (error) *error = "EdgeShard: need 1 <= index <= count";
    return false;
  }
};

}  // namespace diffeocert::verify
