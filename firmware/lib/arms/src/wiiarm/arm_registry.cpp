#include "wiiarm/arm_registry.h"

#include <cstring>

#include "wiiarm/generated/all_arms.h"

namespace wiiarm {

namespace {

// The host's arm-file probe (tests/host/probes/validate_arms.cpp) compiles
// hundreds of fuzzed arms to check each on its own registry of one; it is
// the one build allowed more arms than a registry holds.
#ifndef WIIARM_ARM_PROBE
static_assert(kArmCount + 4 <= ArmRegistry::kCapacity, "no room for run-time arms beside the compiled ones");
#endif
constexpr ArmRegistry kCompiled(kAllArms, kArmCount);

}  // namespace

bool ArmRegistry::put(const ArmDescriptor& arm) {
  for (int i = 0; i < count_; ++i) {
    if (std::strcmp(arms_[i]->name, arm.name) == 0) {
      arms_[i] = &arm;
      return true;
    }
  }
  if (count_ >= kCapacity) return false;
  arms_[count_++] = &arm;
  return true;
}

const ArmDescriptor* ArmRegistry::find(const char* name) const {
  if (name == nullptr) return nullptr;
  for (int i = 0; i < count_; ++i)
    if (std::strcmp(arms_[i]->name, name) == 0) return arms_[i];
  return nullptr;
}

const ArmRegistry& compiledArms() { return kCompiled; }

int armCount() { return kCompiled.count(); }

const ArmDescriptor& armAt(int index) { return kCompiled.at(index); }

const ArmDescriptor* findArm(const char* name) { return kCompiled.find(name); }

}  // namespace wiiarm
