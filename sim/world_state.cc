#include "sim/world_state.h"

#include <cstring>
#include <type_traits>

#include "sim/world.h"
#include "sim/world_impl.h"

namespace ir2l::sim {

size_t WorldState::array_length(FieldKind kind) const {
  const auto n = static_cast<size_t>(stride);
  if (kind == FieldKind::button) return n * static_cast<size_t>(num_buttons > 0 ? num_buttons : 1);
  if (kind == FieldKind::hazard) return n * static_cast<size_t>(num_hazards > 0 ? num_hazards : 1);
  return n;
}

void WorldState::resize(int worlds, int padded, int buttons, int hazards) {
  num_worlds = worlds;
  stride = padded;
  num_buttons = buttons;
  num_hazards = hazards;
  for_each_array([this](FieldKind kind, auto& v) { v.assign(array_length(kind), {}); });
}

namespace {
template <class T>
void mix(uint64_t& h, const T* data, size_t count) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(data);
  for (size_t i = 0; i < count * sizeof(T); ++i) {
    h ^= bytes[i];
    h *= 0x100000001b3ull;
  }
}
}  // namespace

uint64_t WorldState::hash() const {
  uint64_t h = 0xcbf29ce484222325ull;
  const auto n = static_cast<size_t>(num_worlds);
  // the floating-point per-world arrays, the objects world by world, the integer per-world arrays
  auto per_world = [&](bool floating) {
    for_each_array([&](FieldKind kind, const auto& v) {
      using T = typename std::decay_t<decltype(v)>::value_type;
      if (!is_object(kind) && std::is_floating_point_v<T> == floating) mix(h, v.data(), n);
    });
  };
  per_world(true);
  for (int w = 0; w < num_worlds; ++w) {
    for (int b = 0; b < num_buttons; ++b)
      for_each_array([&](FieldKind kind, const auto& v) {
        if (kind == FieldKind::button) mix(h, &v[button_index(b, w)], 1);
      });
    for (int k = 0; k < num_hazards; ++k)
      for_each_array([&](FieldKind kind, const auto& v) {
        if (kind == FieldKind::hazard) mix(h, &v[hazard_index(k, w)], 1);
      });
  }
  per_world(false);
  return h;
}

World load_world(const WorldState& s, int w) { return hd::load_world(s, w); }

void store_world(const World& o, WorldState& s, int w) { hd::store_world(o, s, w); }

}  // namespace ir2l::sim
