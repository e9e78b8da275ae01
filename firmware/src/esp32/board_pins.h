// Every pin and wire-level constant of the ESP32 target, in one place.
// Board: any original-ESP32 DevKit (ESP32-WROOM-32 / -WROVER, "esp32dev");
// only the original ESP32 has Bluetooth Classic, which the Wii Remote needs.
//
// Wiring (see docs/hardware.md for the full picture):
//
//   ESP32 DevKit                     servos / boards
//   ------------                     ---------------
//   GPIO18  PWM out 0  ------------- servo 0 signal (Lynx 6: waist)
//   GPIO19  PWM out 1  ------------- servo 1 signal (shoulder)
//   GPIO21  PWM out 2  ------------- servo 2 signal (elbow)
//   GPIO22  PWM out 3  ------------- servo 3 signal (wrist)
//   GPIO23  PWM out 4  ------------- servo 4 signal (wrist rotate)
//   GPIO25  PWM out 5  ------------- servo 5 signal (gripper)
//   GPIO26  PWM out 6  ------------- (spare)
//   GPIO27  PWM out 7  ------------- (spare)
//   GPIO33  UART2 TX   ----[MAX3232 T1IN -> T1OUT]---- Mini SSC II serial in
//                      `-------------------------------- SSC-32 RX (TTL, direct)
//   GPIO32  pair button -- momentary switch -- GND   (internal pull-up;
//                                                     hold while booting)
//   GND     ------------------------------ servo supply GND, board GND
//   (servo V+ comes from a separate 5-6 V supply, never from the DevKit)
//
// Pins avoided on purpose: 0, 2, 5, 12, 15 (boot strapping), 6-11 (flash),
// 16/17 (wired to the PSRAM on WROVER modules: UART2's usual pins do not
// work there), 14 (PWM glitch at boot), 34-39 (input only), 1/3 (UART0 =
// USB console). Every pin here works on WROOM-32 and WROVER DevKits.
#pragma once

#include <cstdint>

#include "wiiarm/telemetry.h"  // wiiarm::kConsoleBaud

namespace wiiarm {
namespace esp32 {

// USB console (UART0 via the DevKit's USB bridge) runs at wiiarm::kConsoleBaud
// (telemetry.h, the one place for it); CONFIG_ESP_CONSOLE_UART_BAUDRATE in
// firmware/esp32/sdkconfig.defaults must equal it (tests/host/test_esp32_target.py).

// Direct PWM: output index (= ServoCalibration::channel) -> GPIO.
constexpr uint8_t kPwmPins[] = {18, 19, 21, 22, 23, 25, 26, 27};
constexpr uint8_t kPwmOutputCount = sizeof(kPwmPins) / sizeof(kPwmPins[0]);
constexpr uint32_t kServoPwmHz = 50;     // hobby servos: 20 ms period
constexpr uint8_t kServoPwmBits = 16;    // 1 LSB = 20000 us / 65536 = 0.305 us

// Serial servo board on UART2 (Serial2). TX only: the Mini SSC II never
// answers; the SSC-32 can, but nothing here reads it.
// GPIO33: an ordinary I/O pin on WROOM and WROVER (not strapping, not
// PSRAM, not JTAG); the only other use is the 32 kHz crystal, which DevKits
// do not fit.
constexpr int8_t kServoTxPin = 33;
constexpr int8_t kServoRxPin = -1;  // not used
// Must match the board: Mini SSC II 2400 or 9600 (baud jumper), SSC-32U
// 9600 / 38400 / 115200 (its baud button). The application's servo output
// budget must use the same figure (see docs/hardware.md).
constexpr uint32_t kServoBaud = 9600;
// true: idle-low (RS-232 polarity) on the TX pin, for feeding a Mini SSC II
// directly without a MAX3232. Default false: TTL polarity, through a MAX3232
// (which inverts) or straight into an SSC-32's TTL input.
constexpr bool kServoSerialInvert = false;

// Pair button: held (LOW) at boot opens the pairing window for a new remote.
constexpr uint8_t kPairButtonPin = 32;
constexpr uint32_t kPairButtonSampleMs = 100;  // must read LOW this long

// Loop pacing: the loop sleeps until the application's next tick, at least
// one FreeRTOS tick (so the idle task runs) and at most this long (a sanity
// cap; at 100 Hz the wait is below 10 ms anyway).
constexpr uint32_t kMaxLoopSleepMs = 20;

}  // namespace esp32
}  // namespace wiiarm
