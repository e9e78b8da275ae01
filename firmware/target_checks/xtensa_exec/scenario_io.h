// What a scenario prints and where it is measured, the same on both builds:
// on the Xtensa core harness_write is semihosting and the markers are the
// empty functions whose entries the instruction log shows (start.S); on the
// host they are plain stdout and no-ops (host_io.cpp). Every value goes out
// as the hex of its bits, so the two outputs compare bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

extern "C" {
void harness_write(const char* buf, int len);
void harness_mark_begin();
void harness_mark_end();
[[noreturn]] void harness_fail(const char* what);
}

namespace harness {

class Line {
 public:
  explicit Line(char tag) { put(tag); }
  Line& text(const char* s) {
    put(' ');
    for (; *s; ++s) put(*s);
    return *this;
  }
  Line& u32(uint32_t v) {
    put(' ');
    for (int shift = 28; shift >= 0; shift -= 4) put("0123456789abcdef"[(v >> shift) & 15u]);
    return *this;
  }
  Line& f32(float f) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return u32(u);
  }
  Line& floats(const float* f, int n) {
    for (int i = 0; i < n; ++i) f32(f[i]);
    return *this;
  }
  Line& bytes(const uint8_t* b, size_t n) {
    put(' ');
    for (size_t i = 0; i < n; ++i) {
      put("0123456789abcdef"[b[i] >> 4]);
      put("0123456789abcdef"[b[i] & 15u]);
    }
    return *this;
  }
  ~Line() {
    put('\n');
    harness_write(buf_, static_cast<int>(n_));
  }

 private:
  void put(char c) {
    if (n_ < sizeof buf_) buf_[n_++] = c;
  }
  char buf_[1024];
  size_t n_ = 0;
};

// Runs f between the markers. The memory barriers keep the compiler from
// moving the scenario's work (on objects in memory) across them.
template <typename F>
void measure(const char* name, F&& f) {
  Line('S').text(name);
  asm volatile("" ::: "memory");
  harness_mark_begin();
  asm volatile("" ::: "memory");
  f();
  asm volatile("" ::: "memory");
  harness_mark_end();
  asm volatile("" ::: "memory");
}

}  // namespace harness
