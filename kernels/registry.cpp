#include "omni/kernels/registry.h"

#include <algorithm>

#include "omni/error.h"

namespace omni::kernels {

KernelRegistry& KernelRegistry::global() {
  static KernelRegistry registry;
  return registry;
}

void KernelRegistry::add(const Kernel& kernel) {
  for (const Kernel& k : kernels_) {
    if (k.op == kernel.op && k.name == kernel.name) {
      throw Error("kernel '" + std::string(kernel.name) + "' for " + std::string(kernel.op) + " is registered twice");
    }
  }
  kernels_.push_back(kernel);
}

const Kernel* KernelRegistry::select(const PrepareContext& ctx) const {
  const Kernel* best = nullptr;
  for (const Kernel& k : kernels_) {
    if (k.op != ctx.node().op) continue;
    if (best && k.priority <= best->priority) continue;
    if (k.supports && !k.supports(ctx)) continue;
    best = &k;
  }
  return best;
}

const Kernel* KernelRegistry::reference(std::string_view op) const {
  for (const Kernel& k : kernels_) {
    if (k.op == op && k.priority == kReferencePriority) return &k;
  }
  return nullptr;
}

std::vector<const Kernel*> KernelRegistry::kernels_for(std::string_view op) const {
  std::vector<const Kernel*> out;
  for (const Kernel& k : kernels_) {
    if (k.op == op) out.push_back(&k);
  }
  return out;
}

void PrepareContext::require(bool condition, const std::string& message) const {
  if (!condition) throw Error(node_.label() + ": " + message);
}

std::unique_ptr<KernelState> prepare_stateless(const PrepareContext&) { return std::make_unique<KernelState>(); }

}  // namespace omni::kernels
