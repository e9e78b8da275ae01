// Recorded Wii Remote input played back tick by tick (`wiiarm replay`):
// the twin then runs the same application code on exactly the inputs the
// device saw, and its telemetry can be compared with the recording.
//
//   # wiiarm replay input v1
//   init MODE GRIPPER Q0 .. Qn-1           optional: pose at the first tick
//   sync MODE GRIPPER Q0 .. Qn-1           put the arm in this recorded pose
//                                          before the next tick (the part of a
//                                          log before its state is known)
//   console LINE                           typed before the next tick
//   tick T_MS CONNECTED FRESH ACCEL_VALID BUTTONS AX AY AZ
#pragma once

#include <string>
#include <vector>

#include "wiiarm/hal.h"
#include "wiiarm/joint_types.h"

namespace wiiarm::twin {

struct ReplayPose {
  int mode = 0;
  float gripper = 0.f;
  JointArray q{};
  int joints = 0;
};

struct ReplayTick {
  uint32_t t_ms;
  InputSample sample;
  std::vector<std::string> console_before;
  bool sync = false;
  ReplayPose pose;  // when sync
};

struct ReplayInput {
  bool has_init = false;
  ReplayPose init;
  std::vector<ReplayTick> ticks;
  std::vector<std::string> console_after;  // lines after the last tick
};

bool parseReplay(const std::string& path, ReplayInput& out, std::string& err);

class ReplayRemote final : public RemoteLink {
 public:
  explicit ReplayRemote(const ReplayInput& in) : in_(in) {}
  // The sample of the tick being run (set by the twin before each tick).
  void select(size_t index) { index_ = index; }
  InputSample poll(uint32_t now_ms) override;
  void setLeds(uint8_t) override {}
  void rumble(uint16_t) override {}
  void allowNewConnections(bool) override {}

 private:
  const ReplayInput& in_;
  size_t index_ = 0;
  uint32_t last_report_ms_ = 0;
  bool have_report_ = false;
};

}  // namespace wiiarm::twin
