// Log output of the other tasks (ESP-IDF's esp_log, Bluepad32's loge/logi,
// which go through esp_log_writev, and BTstack's printf) as whole console
// lines. Without this they reach UART0 by their own path whenever they
// happen and can land inside a protocol line the console is writing
// (a reply or a telemetry record cut in two).
//
// LogLines assembles the fragments (printf pieces, a line built from several
// logi() calls) into lines and keeps complete ones in a ring; the console
// port sends one only where its own output stands at a line start
// (LineEdge), within its write budget. Every line goes out as
// "# <text>\r\n": a prefix no reply ("ok", "err ", "{") or device line
// ("E ", "T ") uses, so host tools skip it (PROTOCOL.md: any other line is
// not a reply), and terminated, so nothing can be glued to it. Text is
// printable ASCII: CR, ESC (log colours) and other control bytes become
// '?' (a CR alone would end the line for the host, unprefixed); lines
// longer than kLineMax continue on the next, prefixed, line; a line that
// does not fit in the ring is dropped and counted.
//
// Pure, no locks (log_route.cpp serialises the calls), header-only: tested
// on the host (tests/native/test_esp32/test_log_lines.cpp).
#pragma once

#include <cstddef>
#include <cstdint>

namespace wiiarm {
namespace esp32 {

class LogLines {
 public:
  static constexpr size_t kRing = 1536;   // committed lines, bytes
  static constexpr size_t kLineMax = 120;  // text bytes per console line
  static constexpr size_t kOutMax = kLineMax + 4;  // "# " + text + "\r\n"

  void append(const char* s, size_t n) {
    for (size_t i = 0; i < n; ++i) {
      const char c = s[i];
      // "\r\n" (even split between two calls) is a line end; any other CR
      // becomes '?' (never a bare CR on the console).
      if (cr_pending_ && c != '\n') put('?');
      cr_pending_ = c == '\r';
      if (c == '\r') continue;
      if (c == '\n') {
        commit();
        continue;
      }
      const unsigned char u = static_cast<unsigned char>(c);
      put(u < 0x20 || u >= 0x7F ? '?' : c);
    }
  }

  // Length of the next complete line as it goes out (0: none).
  size_t nextLength() const {
    if (count_ == 0) return 0;
    return static_cast<unsigned char>(ring_[head_]);
  }
  // Copies the next line ("# text\r\n") into out and removes it; its
  // length, or 0 (none queued, or out too small: kOutMax always fits).
  size_t pop(char* out, size_t cap) {
    const size_t len = nextLength();
    if (len == 0 || len > cap) return 0;
    for (size_t i = 0; i < len; ++i) out[i] = ring_[(head_ + 1 + i) % kRing];
    head_ = (head_ + 1 + len) % kRing;
    used_ -= 1 + len;
    --count_;
    return len;
  }
  size_t queuedLines() const { return count_; }
  uint32_t droppedLines() const { return dropped_; }
  size_t partialLength() const { return partial_len_; }

 private:
  void put(char c) {
    if (partial_len_ == kLineMax) commit();  // an over-long line continues on the next one
    partial_[partial_len_++] = c;
  }
  void commit() {
    if (partial_len_ == 0) return;  // no empty "# " lines
    const size_t len = partial_len_ + 4;
    partial_len_ = 0;
    if (used_ + 1 + len > kRing) {
      ++dropped_;
      return;
    }
    size_t at = (head_ + used_) % kRing;
    auto push = [&](char c) {
      ring_[at] = c;
      at = (at + 1) % kRing;
    };
    push(static_cast<char>(len));  // kOutMax < 256
    push('#');
    push(' ');
    for (size_t i = 0; i < len - 4; ++i) push(partial_[i]);
    push('\r');
    push('\n');
    used_ += 1 + len;
    ++count_;
  }

  char ring_[kRing] = {};  // [length][line] records
  size_t head_ = 0;
  size_t used_ = 0;
  size_t count_ = 0;
  char partial_[kLineMax] = {};
  size_t partial_len_ = 0;
  bool cr_pending_ = false;
  uint32_t dropped_ = 0;
};

// Whether a stream's own output stands at a line start (the last byte
// written was a line feed), so a whole foreign line may go in between.
class LineEdge {
 public:
  void wrote(const char* data, size_t len) {
    if (len > 0) at_start_ = data[len - 1] == '\n';
  }
  bool atStart() const { return at_start_; }

 private:
  bool at_start_ = true;
};

}  // namespace esp32
}  // namespace wiiarm
