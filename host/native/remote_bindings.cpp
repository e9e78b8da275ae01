// What an operator sees of the remote, from the firmware and twin code: the
// control and LED tables of the teleop code (button_map.h) and the
// scripted remote's tilt -> accelerometer model (scripted_remote.h). A
// virtual remote on the host (wiiarm view) labels its controls and makes
// its accelerometer counts with these, never with a copy.
#include <nanobind/nanobind.h>

#include <cmath>

#include "array_io.h"
#include "bindings.h"
#include "scripted_remote.h"
#include "wiiarm/control_mode.h"
#include "wiiarm/device_mapping.h"

namespace wiiarm::host {

namespace {
// The scripted remote's default counts per g (`gravity` in a .wiis script).
constexpr float kScriptGravityCounts = 104.f;
}  // namespace

void bindRemote(nb::module_& m) {
  m.def("controls", [] {
    size_t n = 0;
    const DeviceMapping* wii = deviceMapping(InputDevice::kWiiRemote);
    nb::list buttons;
    for (size_t i = 0; i < wii->row_count; ++i) {
      const ControlRow& r = wii->rows[i];
      buttons.append(nb::make_tuple(r.control, r.cartesian, r.spherical, r.joint));
    }
    const LedRow* leds = ledRows(&n);
    nb::list led_rows;
    for (size_t i = 0; i < n; ++i) led_rows.append(nb::make_tuple(leds[i].state, leds[i].mask, leds[i].leds));
    nb::dict d;
    d["buttons"] = buttons;
    d["leds"] = led_rows;
    return d;
  }, "The operator's tables (firmware/lib/teleop button_map.h): 'buttons': (control, cartesian,\n"
     "spherical, joint) per row; 'leds': (state, mask, text) per row, mask bit0 = LED1.");
  m.def("accel_for_tilt", [](float pitch_deg, float roll_deg, float g_counts) {
    if (!(std::isfinite(pitch_deg) && std::isfinite(roll_deg) && std::isfinite(g_counts)))
      throw nb::value_error("accel_for_tilt: pitch, roll and gravity must be finite");
    int16_t a[3];
    twin::accelForTilt(pitch_deg, roll_deg, g_counts, a);
    return nb::make_tuple(a[0], a[1], a[2]);
  }, "pitch_deg"_a, "roll_deg"_a, "g_counts"_a = kScriptGravityCounts,
     "Raw accelerometer counts (x, y, z) of a remote held still at this tilt (degrees, nose up\n"
     "and left side down positive): the scripted remote's model (`tilt` in a .wiis script).");
}

}  // namespace wiiarm::host
