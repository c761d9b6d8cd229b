// Mutable state of N worlds, structure-of-arrays: one contiguous array per field, padded to
// `stride` (a multiple of the SIMD block), the MuJoCo model/data split with TaskParams as the model.
// The fields are the rows of world_fields.h.
#pragma once

#include <cstdint>
#include <vector>

#include "common/aligned.h"
#include "common/hd.h"
#include "sim/world_fields.h"

namespace ir2l::sim {

// lanes per SIMD block; every world array is padded to a multiple of it
inline constexpr int kBlock = 16;
inline constexpr int kMaxButtons = 4;
inline constexpr int kMaxHazards = 32;

struct WorldState {
  int num_worlds = 0;
  int stride = 0;  // padded length of every per-world array
  int num_buttons = 0;
  int num_hazards = 0;

  // one padded array per row of the field table (world_fields.h: what each one holds); objects
  // (buttons, hazards) block-interleaved, element (object k, world w) at object_index(k, w, count)
#define IR2L_WORLD_ARRAY(T, name, kind, member) AlignedVector<T> name;
  IR2L_WORLD_FIELDS(IR2L_WORLD_ARRAY)
#undef IR2L_WORLD_ARRAY

  IR2L_HD static size_t object_index(int k, int w, int count) {
    return (static_cast<size_t>(w / kBlock) * static_cast<size_t>(count) + static_cast<size_t>(k)) * kBlock +
           static_cast<size_t>(w % kBlock);
  }
  size_t button_index(int b, int w) const { return object_index(b, w, num_buttons); }
  size_t hazard_index(int k, int w) const { return object_index(k, w, num_hazards); }
  // the length of an array of this kind: stride, times the object count (at least 1) for objects
  size_t array_length(FieldKind kind) const;

  // f(kind, array) for every array, in the field table's order
#define IR2L_WORLD_VISIT(T, name, kind, member) f(FieldKind::kind, name);
  template <class F>
  void for_each_array(F&& f) {
    IR2L_WORLD_FIELDS(IR2L_WORLD_VISIT)
  }
  template <class F>
  void for_each_array(F&& f) const {
    IR2L_WORLD_FIELDS(IR2L_WORLD_VISIT)
  }
#undef IR2L_WORLD_VISIT

  void resize(int worlds, int padded, int buttons, int hazards);
  // FNV-1a over every field's bytes for the first num_worlds worlds (determinism tests)
  uint64_t hash() const;
};

}  // namespace ir2l::sim
