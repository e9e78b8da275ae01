#include "console_ports.h"

#include <fcntl.h>
#include <pty.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>

namespace wiiarm::twin {

PtyPort::PtyPort(const std::string& link, bool paced_by_reader) : link_(link), paced_(paced_by_reader) {
  int slave = -1;
  char name[256] = {0};
  if (openpty(&master_, &slave, name, nullptr, nullptr) != 0) {
    master_ = -1;
    return;
  }
  // Raw mode: the console protocol is bytes, not a terminal session (no
  // echo, no line editing, no CR/LF translation).
  termios t{};
  tcgetattr(slave, &t);
  cfmakeraw(&t);
  tcsetattr(slave, TCSANOW, &t);
  fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
  slave_keepalive_ = slave;
  slave_path_ = name;
  if (!link_.empty()) {
    unlink(link_.c_str());
    if (symlink(slave_path_.c_str(), link_.c_str()) != 0) link_.clear();
  }
}

PtyPort::~PtyPort() {
  if (!link_.empty()) unlink(link_.c_str());
  if (master_ >= 0) close(master_);
  if (slave_keepalive_ >= 0) close(slave_keepalive_);
}

int PtyPort::read() {
  unsigned char c;
  const ssize_t n = ::read(master_, &c, 1);
  return n == 1 ? c : -1;
}

size_t PtyPort::kernelQueued() const {
  // What the client has not read yet, as its side of the pty sees it.
  int queued = 0;
  if (slave_keepalive_ < 0 || ioctl(slave_keepalive_, FIONREAD, &queued) != 0 || queued < 0) return 0;
  return size_t(queued);
}

void PtyPort::drainRing() {
  while (ring_len_ > 0) {
    const size_t chunk = ring_head_ + ring_len_ <= kRing ? ring_len_ : kRing - ring_head_;
    const ssize_t n = ::write(master_, ring_ + ring_head_, chunk);
    if (n <= 0) return;  // full (EAGAIN): later
    ring_head_ = (ring_head_ + size_t(n)) % kRing;
    ring_len_ -= size_t(n);
  }
  ring_head_ = 0;
}

void PtyPort::write(const char* data, size_t len) {
  drainRing();
  while (len > 0 && ring_len_ == 0) {
    const ssize_t n = ::write(master_, data, len);
    if (n <= 0) break;
    data += n;
    len -= size_t(n);
  }
  // What the kernel would not take now waits here, in order, never dropped
  // (the console writes at most writable(), which the ring can hold).
  for (; len > 0; ++data, --len) {
    if (ring_len_ == kRing) {
      dropped_ += uint32_t(len);
      return;
    }
    ring_[(ring_head_ + ring_len_++) % kRing] = *data;
  }
}

size_t PtyPort::writable() {
  drainRing();
  // In real time the ring is only a stopgap for what the kernel refused: a
  // device's transmit buffer is small, and so is what the console may queue.
  const size_t cap = paced_ ? kRing : kWindow;
  if (paced_ || ring_len_ > 0) return ring_len_ < cap ? cap - ring_len_ : 0;
  const size_t queued = kernelQueued();
  return queued < kWindow ? kWindow - queued : 0;
}

size_t PtyPort::unread() {
  drainRing();
  return ring_len_ + kernelQueued();
}

StreamPort::StreamPort(const std::string& out_path) {
  if (out_path.empty() || out_path == "-") {
    out_ = stdout;
    owns_ = false;
  } else {
    out_ = std::fopen(out_path.c_str(), "w");
    owns_ = out_ != nullptr;
  }
}

StreamPort::~StreamPort() {
  if (owns_) std::fclose(static_cast<FILE*>(out_));
  else if (out_) std::fflush(static_cast<FILE*>(out_));
}

void StreamPort::push(const std::string& line) {
  if (pos_ == pending_.size()) {
    pending_.clear();
    pos_ = 0;
  }
  pending_ += line;
  pending_ += '\n';
}

int StreamPort::read() {
  if (pos_ >= pending_.size()) return -1;
  return static_cast<unsigned char>(pending_[pos_++]);
}

void StreamPort::write(const char* data, size_t len) {
  if (out_) std::fwrite(data, 1, len, static_cast<FILE*>(out_));
}

}  // namespace wiiarm::twin
