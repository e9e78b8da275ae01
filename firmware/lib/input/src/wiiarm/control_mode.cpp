#include "wiiarm/control_mode.h"

namespace wiiarm {

namespace {
const LedRow kLedTable[] = {
    {"cartesian", kLedsCartesian, "1 . (3) ."},
    {"spherical", kLedsSpherical, ". 2 (3) ."},
    {"joint", kLedsJoint, ". . (3) 4"},
    {"cartesian, orientation hold", kLedsCartesianOrient, "1 2 (3) ."},
    {"spherical, orientation hold", kLedsSphericalOrient, ". 2 (3) 4"},
    {"going home", kLedsHoming, "1 . (3) 4"},
    {"emergency hold", kLedsHold, "1 2 (3) 4"},
};
}  // namespace

const char* modeName(Mode m) {
  switch (m) {
    case Mode::Cartesian: return "cartesian";
    case Mode::Spherical: return "spherical";
    case Mode::Joint: return "joint";
  }
  return "?";
}

Mode nextMode(Mode m) {
  switch (m) {
    case Mode::Cartesian: return Mode::Spherical;
    case Mode::Spherical: return Mode::Joint;
    case Mode::Joint: return Mode::Cartesian;
  }
  return Mode::Cartesian;
}

uint8_t modeLeds(Mode m, bool orientation_hold) {
  switch (m) {
    case Mode::Cartesian: return orientation_hold ? kLedsCartesianOrient : kLedsCartesian;
    case Mode::Spherical: return orientation_hold ? kLedsSphericalOrient : kLedsSpherical;
    case Mode::Joint: return kLedsJoint;
  }
  return kLedsCartesian;
}

const LedRow* ledRows(size_t* count) {
  if (count) *count = sizeof(kLedTable) / sizeof(kLedTable[0]);
  return kLedTable;
}

}  // namespace wiiarm
