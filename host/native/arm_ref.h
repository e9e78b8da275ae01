// An arm as the bindings take it from Python: the name of an arm compiled
// into the extension, or an ArmData (an arm file's descriptor read at run
// time, firmware/lib/arm_text), which the solver and the application loop
// then use exactly as a compiled one.
#pragma once

#include <nanobind/nanobind.h>

#include <memory>

#include "wiiarm/arm_descriptor.h"
#include "wiiarm/arm_text.h"

namespace wiiarm::host {

struct ArmRef {
  const ArmDescriptor* arm = nullptr;
  std::shared_ptr<const RuntimeArm> runtime;  // set: `arm` points into it (kept alive)
};

// str (a compiled arm's name) or ArmData; ValueError naming the known arms
// for an unknown name, TypeError for anything else.
ArmRef armRef(nanobind::handle obj);
// A compiled arm by name; ValueError naming the known arms.
ArmRef compiledArm(const char* name);

}  // namespace wiiarm::host
