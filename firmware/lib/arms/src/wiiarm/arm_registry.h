// The arms one application can run, found by the name of their arm file.
// The firmware's are the ones compiled into it (the generated descriptors);
// host tools add arms read from an arm file at run time (arm_text.h), which
// replace a compiled arm of the same name for that application only.
#pragma once

#include "wiiarm/arm_descriptor.h"

namespace wiiarm {

class ArmRegistry {
 public:
  // Room for every compiled arm and a few read at run time (arm_registry.cpp
  // checks the compiled ones leave room). Not taken from the generated
  // headers, so the class is the same in every build that includes it.
  static constexpr int kCapacity = 16;

  // Empty (tests and host tools fill their own).
  constexpr ArmRegistry() = default;
  // The arms of `list` (sorted by name, as the generator writes them).
  constexpr ArmRegistry(const ArmDescriptor* const* list, int n) {
    for (int i = 0; i < n && i < kCapacity; ++i) arms_[count_++] = list[i];
  }

  // Adds `arm` by reference (the caller keeps it alive as long as the
  // registry): it takes the place of an arm of the same name, else it is
  // appended. false: the registry is full (nothing changed).
  bool put(const ArmDescriptor& arm);

  int count() const { return count_; }
  const ArmDescriptor& at(int index) const { return *arms_[index]; }
  // nullptr when no arm has that name.
  const ArmDescriptor* find(const char* name) const;

 private:
  const ArmDescriptor* arms_[kCapacity] = {};
  int count_ = 0;
};

// The arms compiled into this build.
const ArmRegistry& compiledArms();

// The same, shorter, for the programs and tests that only know those.
int armCount();
const ArmDescriptor& armAt(int index);
const ArmDescriptor* findArm(const char* name);

}  // namespace wiiarm
