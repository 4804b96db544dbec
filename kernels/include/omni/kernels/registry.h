// Kernels by op type. Each kernel file registers its kernels with OMNI_REGISTER_KERNEL; the
// runtime asks for the best supported kernel of a node once, at load.
#pragma once

#include <string_view>
#include <vector>

#include "omni/kernels/kernel.h"

namespace omni::kernels {

class KernelRegistry {
 public:
  static KernelRegistry& global();
  void add(const Kernel& kernel);
  // The supported kernel of highest priority for the node, or nullptr.
  const Kernel* select(const PrepareContext& ctx) const;
  // The reference kernel of an op, or nullptr.
  const Kernel* reference(std::string_view op) const;
  std::vector<const Kernel*> kernels_for(std::string_view op) const;

 private:
  std::vector<Kernel> kernels_;
};

namespace detail {
struct KernelRegistrar {
  explicit KernelRegistrar(const Kernel& kernel) { KernelRegistry::global().add(kernel); }
};
}  // namespace detail

#define OMNI_REGISTER_KERNEL(id, ...) \
  static const ::omni::kernels::detail::KernelRegistrar omni_kernel_registrar_##id(::omni::kernels::Kernel __VA_ARGS__)

}  // namespace omni::kernels
