// ESP-IDF entry point: initialises NVS (nvs_boot.h), then brings up BTstack
// and Bluepad32 with the Arduino platform. Arduino's setup()/loop()
// (main.cpp) start on their own task once Bluepad32 reports init complete:
// the Arduino platform's on_init_complete calls arduino_bootstrap() when
// CONFIG_AUTOSTART_ARDUINO is off.
//
// This is the documented start-up sequence of the Bluepad32 Arduino
// integration, written against esp-idf-arduino-bluepad32-template @ c96e1b4
// (template 4.2.1, Bluepad32 4.2.0, BTstack 1.6.2):
//   btstack_init()                 components/btstack/include/btstack_port_esp32.h
//   uni_platform_set_custom()      components/bluepad32/include/platform/uni_platform.h
//   get_arduino_platform()         components/bluepad32_arduino/include/arduino_platform.h
//   uni_init()                     components/bluepad32/include/uni_init.h
//   btstack_run_loop_execute()     components/btstack/src/btstack_run_loop.h
// btstack_stdio_init() is deliberately not called: it would install its own
// UART driver on the console UART, which belongs to Arduino's Serial here
// (CONFIG_BLUEPAD32_USB_CONSOLE_ENABLE=n, see firmware/esp32/sdkconfig.defaults).
#include "sdkconfig.h"

#include <stddef.h>

#include <btstack_port_esp32.h>
#include <btstack_run_loop.h>
#include <nvs_flash.h>

#include <arduino_platform.h>
#include <uni.h>

#include "log_route.h"
#include "nvs_boot.h"

#if CONFIG_AUTOSTART_ARDUINO
#error "WiiArm needs CONFIG_AUTOSTART_ARDUINO=n (firmware/esp32/sdkconfig.defaults)"
#endif
#ifndef CONFIG_BLUEPAD32_PLATFORM_CUSTOM
#error "WiiArm needs CONFIG_BLUEPAD32_PLATFORM_CUSTOM=y (firmware/esp32/sdkconfig.defaults)"
#endif
#if CONFIG_BLUEPAD32_USB_CONSOLE_ENABLE
#error "Bluepad32's console would take UART0 from the WiiArm console: set CONFIG_BLUEPAD32_USB_CONSOLE_ENABLE=n"
#endif

static wiiarm_nvs_boot_t s_nvs_boot = WIIARM_NVS_OK;

wiiarm_nvs_boot_t wiiarm_nvs_boot_state(void) { return s_nvs_boot; }

// Once initialised, later nvs_flash_init() calls (Bluepad32, BTstack,
// Arduino) return ESP_OK at once (NVSPartitionManager::init_partition finds
// the partition) and never erase.
static void init_nvs(void) {
  esp_err_t err = nvs_flash_init();
  if (err == ESP_ERR_NVS_NO_FREE_PAGES || err == ESP_ERR_NVS_NEW_VERSION_FOUND) {
    s_nvs_boot = err == ESP_ERR_NVS_NO_FREE_PAGES ? WIIARM_NVS_ERASED_NO_FREE_PAGES : WIIARM_NVS_ERASED_NEW_VERSION;
    if (nvs_flash_erase() == ESP_OK) err = nvs_flash_init();
  }
  if (err != ESP_OK) s_nvs_boot = WIIARM_NVS_FAILED;
}

void app_main(void) {
  // First: every later log line (IDF, Bluepad32, BTstack) goes through the
  // console as a whole "# " line (log_route.h).
  wiiarm_log_route_begin();
  init_nvs();
  // BTstack on the ESP32 VHCI controller.
  btstack_init();
  // Must come before uni_init(): the Arduino platform bridges Bluepad32 (CPU0)
  // to the Arduino task (CPU1).
  uni_platform_set_custom(get_arduino_platform());
  uni_init(0, NULL);
  // Runs the BTstack loop on this task for ever.
  btstack_run_loop_execute();
}
