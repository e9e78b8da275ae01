#include "log_route.h"

#include <cstdarg>
#include <cstdio>

#include <esp_log.h>
#include <freertos/FreeRTOS.h>
#include <sys/reent.h>

#include "log_lines.h"

static_assert(WIIARM_LOG_LINE_MAX == wiiarm::esp32::LogLines::kOutMax, "log_route.h");

namespace {

wiiarm::esp32::LogLines g_lines;
// Producers run on both cores (BTstack on CPU0, the Arduino task on CPU1):
// a spinlock, held only to copy bytes, never while formatting.
portMUX_TYPE g_lock = portMUX_INITIALIZER_UNLOCKED;

void append(const char* s, size_t n) {
  portENTER_CRITICAL(&g_lock);
  g_lines.append(s, n);
  portEXIT_CRITICAL(&g_lock);
}

// esp_log's output function (vprintf_like_t). Formats on the caller's
// stack (hence the larger main-task stack, sdkconfig.defaults); text past
// the buffer is cut and marked.
int logVprintf(const char* fmt, va_list args) {
  char buf[160];
  const int n = std::vsnprintf(buf, sizeof buf, fmt, args);
  if (n <= 0) return n;
  const size_t len = static_cast<size_t>(n) < sizeof buf ? static_cast<size_t>(n) : sizeof buf - 1;
  append(buf, len);
  if (static_cast<size_t>(n) >= sizeof buf) append("~\n", 2);
  return n;
}

// stdout/stderr: unbuffered, so each write comes here as it is made.
int streamWrite(void* /*cookie*/, const char* data, int len) {
  if (len > 0) append(data, static_cast<size_t>(len));
  return len;
}

}  // namespace

extern "C" void wiiarm_log_route_begin(void) {
  esp_log_set_vprintf(&logVprintf);
  // newlib: a FILE whose writes call streamWrite. Allocated once, at boot.
  // funopen() itself: newlib's fwopen() macro casts to int (*)(), which is
  // no function pointer type C++ accepts.
  FILE* f = funopen(nullptr, nullptr, &streamWrite, nullptr, nullptr);
  if (f == nullptr) return;  // stdout stays on UART0: rare lines may still cut in
  setvbuf(f, nullptr, _IONBF, 0);
  // New tasks take their standard streams from _GLOBAL_REENT (ESP-IDF
  // 5.4's newlib/reent_init.c); the current task (app_main: BTstack's) is
  // set here. Tasks started before app_main keep UART0 (they rarely print).
#ifdef _REENT_STDOUT
  _REENT_STDOUT(_GLOBAL_REENT) = f;  // as esp_newlib_init_global_stdio() does
  _REENT_STDERR(_GLOBAL_REENT) = f;
#else
  _GLOBAL_REENT->_stdout = f;
  _GLOBAL_REENT->_stderr = f;
#endif
  stdout = f;
  stderr = f;
}

extern "C" size_t wiiarm_log_route_next_length(void) {
  portENTER_CRITICAL(&g_lock);
  const size_t n = g_lines.nextLength();
  portEXIT_CRITICAL(&g_lock);
  return n;
}

extern "C" size_t wiiarm_log_route_pop(char* out, size_t cap) {
  portENTER_CRITICAL(&g_lock);
  const size_t n = g_lines.pop(out, cap);
  portEXIT_CRITICAL(&g_lock);
  return n;
}

extern "C" uint32_t wiiarm_log_route_dropped(void) {
  portENTER_CRITICAL(&g_lock);
  const uint32_t n = g_lines.droppedLines();
  portEXIT_CRITICAL(&g_lock);
  return n;
}
