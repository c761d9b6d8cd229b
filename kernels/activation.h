// Activations fused into the dense kernels' epilogues.
#pragma once

namespace ir2l::kernels {

enum class Activation { kIdentity, kTanh };

inline const char* activation_name(Activation a) { return a == Activation::kTanh ? "tanh" : "identity"; }

}  // namespace ir2l::kernels
