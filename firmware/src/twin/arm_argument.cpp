#include "arm_argument.h"

#include <fstream>
#include <iterator>

namespace wiiarm::twin {

const ArmDescriptor* armArgument(const std::string& arg, RuntimeArm& storage, std::string& err) {
  if (arg.empty() || arg[0] != '@') {
    if (const ArmDescriptor* arm = findArm(arg.c_str())) return arm;
    err = "unknown arm '" + arg + "' (known: ";
    for (int i = 0; i < armCount(); ++i) err += std::string(i ? ", " : "") + armAt(i).name;
    err += "; or @FILE, a descriptor text)";
    return nullptr;
  }
  const std::string path = arg.substr(1);
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    err = path + ": cannot read the arm descriptor";
    return nullptr;
  }
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  char why[256];
  if (!parseArmText(text.data(), text.size(), storage, why, sizeof why)) {
    err = path + ": " + why;
    return nullptr;
  }
  return &storage.arm;
}

ArmRegistry registryWith(const ArmDescriptor& arm) {
  ArmRegistry r = compiledArms();
  r.put(arm);  // room for it: kCapacity is more than the compiled arms
  return r;
}

}  // namespace wiiarm::twin
