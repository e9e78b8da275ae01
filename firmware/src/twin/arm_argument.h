// The arm a host program (the twin, kin) is told to use: a compiled arm's
// name, or @FILE, a descriptor text (firmware/lib/arm_text) that the Python
// tools write of an arm file -- how `wiiarm-twin --arm arms/so101.toml` and
// `wiiarm fk --arm arms/so101.toml` run an arm without a rebuild.
#pragma once

#include <string>

#include "wiiarm/arm_registry.h"
#include "wiiarm/arm_text.h"

namespace wiiarm::twin {

// nullptr: err says why (unknown name with the known ones, unreadable file,
// or the text's line and problem). A run-time arm is read into `storage`.
const ArmDescriptor* armArgument(const std::string& arg, RuntimeArm& storage, std::string& err);

// The compiled arms plus `arm` (replacing one of its name).
ArmRegistry registryWith(const ArmDescriptor& arm);

}  // namespace wiiarm::twin
