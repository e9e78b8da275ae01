// Hold on silence, whatever is held: the one rule for "this device's input
// is lost", for every device in the device table (device_mapping.h). The
// teleop core stops the target on it and the governor (safety_governor.h)
// freezes every servo on it, both from this function.
//
// A device is expected to report while anything it streams could move the
// arm: a Wii Remote in accelerometer mode (tilt always drives), any device
// with a stick or trigger away from rest, and a device that streams reports
// (a Wii Remote with a Nunchuk, every gamepad) with any control held --
// buttons, d-pad, shoulder buttons, C / Z. Such a device silent for longer
// than the timeout has lost its input: its last report would go on driving
// the arm. A Wii Remote without the accelerometer reports only when a button
// changes, so for it a held button is no loss; only the link state counts.
#pragma once

#include <cstdint>

#include "wiiarm/input_sample.h"
#include "wiiarm/operator_intent.h"

namespace wiiarm {

// Whether the sample's device must keep reporting while it is in this state.
bool expectsReports(const InputSample& s);

// The link now: disconnected (no device, or one the table does not know),
// input lost (expectsReports and the latest report older than timeout_ms;
// wrap-safe, a report stamped "in the future" is fresh), or ok. Pure.
LinkState inputLink(const InputSample& s, uint32_t now_ms, uint16_t timeout_ms);

}  // namespace wiiarm
