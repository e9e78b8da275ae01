#include "memory_ports.h"

namespace wiiarm::host {

void ConsolePort::write(const char* data, size_t len) {
  // The console writes whole lines in one go today, but a line may be split
  // across writes when a reply is drained in pieces: keep the tail.
  size_t start = 0;
  for (size_t i = 0; i < len; ++i) {
    if (data[i] != '\n') continue;
    if (partial_.empty()) {
      line(data + start, i - start);
    } else {
      partial_.append(data + start, i - start);
      line(partial_.data(), partial_.size());
      partial_.clear();
    }
    start = i + 1;
  }
  partial_.append(data + start, len - start);
}

void ConsolePort::line(const char* text, size_t len) {
  if (len && text[len - 1] == '\r') --len;
  const uint32_t now = clock_.millis();
  if (len >= 2 && text[0] == 'T' && text[1] == ' ') {
    uint8_t frame[2048];
    if (parseTelemetryLine(text, len, frame, sizeof frame) > 0) {
      out_.telemetry.push_back({now, std::string(text, len)});
    } else {
      ++out_.telemetry_bad;
      out_.replies.push_back({now, std::string(text, len)});  // kept visible
    }
  } else if (len >= 2 && text[0] == 'E' && text[1] == ' ') {
    out_.events.push_back({now, std::string(text + 2, len - 2)});
  } else if (len > 0) {
    out_.replies.push_back({now, std::string(text, len)});
  }
}

}  // namespace wiiarm::host
