// Routes ESP-IDF's log output (esp_log, which Bluepad32's loge/logi use too)
// and stdout/stderr (BTstack's printf, printf_hexdump) into one LogLines
// queue the console drains between its own lines (log_lines.h says why).
// C linkage: app_main.c installs it first thing, before BTstack and
// Bluepad32 print anything.
#pragma once

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

// esp_log_set_vprintf() and stdout/stderr of every task (the current one
// and, through _GLOBAL_REENT, those created later) into the queue.
void wiiarm_log_route_begin(void);
// Length of the next queued line (0: none); pops it into out (cap >=
// WIIARM_LOG_LINE_MAX) and returns its length. Any task.
size_t wiiarm_log_route_next_length(void);
size_t wiiarm_log_route_pop(char* out, size_t cap);
uint32_t wiiarm_log_route_dropped(void);

#define WIIARM_LOG_LINE_MAX 124  // LogLines::kOutMax (static_assert'ed in log_route.cpp)

#ifdef __cplusplus
}
#endif
