// What happened to NVS at boot. app_main() initialises NVS itself, before
// Bluepad32, BTstack and Arduino do: each of them erases the whole NVS
// partition when nvs_flash_init() answers ESP_ERR_NVS_NO_FREE_PAGES or
// ESP_ERR_NVS_NEW_VERSION_FOUND (uni_property_init(), btstack_tlv_esp32.c,
// initArduino()), which silently loses the settings and the pairings. Doing
// it first changes nothing about the outcome (the partition must be erased
// to be usable) but the firmware knows, and status reports it.
#pragma once

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  WIIARM_NVS_OK = 0,                 // initialised, nothing lost
  WIIARM_NVS_ERASED_NO_FREE_PAGES,   // full or damaged partition: erased, everything stored was lost
  WIIARM_NVS_ERASED_NEW_VERSION,     // written by a newer NVS format (another firmware): erased
  WIIARM_NVS_FAILED,                 // could not be initialised even after erasing: nothing persists
} wiiarm_nvs_boot_t;

// Set once by app_main() before anything else runs.
wiiarm_nvs_boot_t wiiarm_nvs_boot_state(void);

#ifdef __cplusplus
}
#endif
