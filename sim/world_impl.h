// load_world / store_world for any structure-of-arrays view S with WorldState's field names and
// button_index / hazard_index: WorldState on the CPU (world_state.cc), the raw-pointer view of
// device memory in the CUDA backend (sim/cuda/). Both walk the field table (world_fields.h).
// Internal linkage: each translation unit its own copy.
#pragma once

#include <cstddef>

#include "common/hd.h"
#include "sim/world.h"
#include "sim/world_fields.h"

namespace ir2l::sim::hd {
namespace {

// where element k (an object index; 0 for a per-world field) of world w sits in an array of this kind
template <class S>
IR2L_HD size_t field_index(const S& s, FieldKind kind, int k, int w) {
  if (kind == FieldKind::button) return s.button_index(k, w);
  if (kind == FieldKind::hazard) return s.hazard_index(k, w);
  return static_cast<size_t>(w);
}

// how many elements one world has in an array of this kind
template <class S>
IR2L_HD int field_count(const S& s, FieldKind kind) {
  if (kind == FieldKind::button) return s.num_buttons;
  if (kind == FieldKind::hazard) return s.num_hazards;
  return 1;
}

template <class S>
IR2L_HD World load_world(const S& s, int w) {
  World o;
#define IR2L_LOAD_FIELD(T, name, kind, member) \
  for (int k = 0; k < field_count(s, FieldKind::kind); ++k) o.member = s.name[field_index(s, FieldKind::kind, k, w)];
  IR2L_WORLD_FIELDS(IR2L_LOAD_FIELD)
#undef IR2L_LOAD_FIELD
  return o;
}

template <class S>
IR2L_HD void store_world(const World& o, S& s, int w) {
#define IR2L_STORE_FIELD(T, name, kind, member) \
  for (int k = 0; k < field_count(s, FieldKind::kind); ++k) s.name[field_index(s, FieldKind::kind, k, w)] = o.member;
  IR2L_WORLD_FIELDS(IR2L_STORE_FIELD)
#undef IR2L_STORE_FIELD
}

}  // namespace
}  // namespace ir2l::sim::hd
