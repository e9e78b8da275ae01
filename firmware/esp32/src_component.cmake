# The ESP-IDF component for firmware/src (PlatformIO's src_dir): only the
# ESP32 target's sources. Included from firmware/src/CMakeLists.txt; the
# portable libraries (firmware/lib) and ArduinoEigen are built by
# PlatformIO's library finder, not here.
file(GLOB WIIARM_ESP32_SRCS
     "${CMAKE_CURRENT_LIST_DIR}/../src/esp32/*.c"
     "${CMAKE_CURRENT_LIST_DIR}/../src/esp32/*.cpp")

idf_component_register(SRCS ${WIIARM_ESP32_SRCS}
                       INCLUDE_DIRS "${CMAKE_CURRENT_LIST_DIR}/../src/esp32"
                       REQUIRES arduino bluepad32 bluepad32_arduino btstack nvs_flash esp_timer freertos)
