// meshbits (private): an open-addressing hash table from nonzero 64-bit grid-cell keys to a small
// value, for the hash grids of src/fracture (the cutters' rounding proof in cutter_mesh.cpp, the
// grouped self-intersection test in copyleft/boolean_cgal.cpp). Linear probing, power-of-two
// capacity kept at least twice the number of keys; no erase, no iteration.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace meshbits::fracture_detail {

template <class Value>
class CellTable {
 public:
  explicit CellTable(size_t expected) {
    size_t n = 64;
    while (n < 2 * expected) n *= 2;
    keys_.assign(n, 0);
    values_.assign(n, Value{});
  }

  // The value of `key` (nonzero), inserted as Value{} when absent (then *added is true). The
  // reference is valid until the next insertion.
  Value& at(uint64_t key, bool* added = nullptr) {
    size_t i = slot(key);
    const bool absent = keys_[i] == 0;
    if (absent) {
      if (2 * (count_ + 1) > keys_.size()) {
        grow();
        i = slot(key);
      }
      keys_[i] = key;
      ++count_;
    }
    if (added) *added = absent;
    return values_[i];
  }

  // The value of `key`, or nullptr when absent.
  const Value* find(uint64_t key) const {
    const size_t i = slot(key);
    return keys_[i] == 0 ? nullptr : &values_[i];
  }

  size_t size() const { return count_; }

 private:
  size_t slot(uint64_t key) const {
    const size_t mask = keys_.size() - 1;
    // MurmurHash3's 64-bit finalizer: every key bit reaches the low bits. (A multiply and a
    // fixed shift left the z index of packed (x, y, z) keys, bits 42 and up, out of the slot: keys
    // differing only in z all probed one chain.)
    uint64_t h = key;
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ull;
    h ^= h >> 33;
    size_t i = static_cast<size_t>(h) & mask;
    while (keys_[i] != 0 && keys_[i] != key) i = (i + 1) & mask;
    return i;
  }
  void grow() {
    std::vector<uint64_t> keys = std::move(keys_);
    std::vector<Value> values = std::move(values_);
    keys_.assign(2 * keys.size(), 0);
    values_.assign(2 * keys.size(), Value{});
    for (size_t i = 0; i < keys.size(); ++i)
      if (keys[i] != 0) {
        const size_t j = slot(keys[i]);
        keys_[j] = keys[i];
        values_[j] = values[i];
      }
  }

  std::vector<uint64_t> keys_;
  std::vector<Value> values_;
  size_t count_ = 0;
};

}  // namespace meshbits::fracture_detail
