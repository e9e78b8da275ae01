// Pairing lockout: once a remote has been paired, nobody else's Wii Remote
// may connect to the arm unless the user asks for it -- the pair button held
// at boot, or a console command -- which opens a window (default 60 s).
// A window closes when it expires or when a remote connects. Before the very
// first pairing new connections are allowed (that is how the first remote
// gets in). Pure logic: the app persists hasPairedBefore() and forwards
// allowNewConnections() to RemoteLink::allowNewConnections() on change.
// Deliberately there is no "forget remotes" here: the policy never erases
// Bluetooth keys; that stays an explicit user action elsewhere.
#pragma once

#include <cstdint>

namespace wiiarm {

class PairingPolicy {
 public:
  static constexpr uint32_t kDefaultWindowMs = 60000;

  // At boot. pair_requested (button held) opens a window from now_ms.
  void begin(bool has_paired_before, bool pair_requested, uint32_t now_ms,
             uint32_t window_ms = kDefaultWindowMs);
  // Console "pair" command: (re)opens the window from now_ms.
  void openWindow(uint32_t now_ms, uint32_t window_ms = kDefaultWindowMs);
  void closeWindow();

  bool allowNewConnections(uint32_t now_ms) const;
  bool windowOpen(uint32_t now_ms) const;
  uint32_t windowRemainingMs(uint32_t now_ms) const;  // 0 when closed

  // A remote connected: closes the window and marks the device paired.
  // Returns true when hasPairedBefore() changed (the app must persist it).
  bool onRemoteConnected(uint32_t now_ms);
  bool hasPairedBefore() const { return paired_; }

  // The whole state, for a state snapshot (the window is timed by the clock).
  bool windowFlag() const { return window_; }
  uint32_t windowStart() const { return window_start_; }
  uint32_t windowLength() const { return window_len_; }
  void restore(bool paired, bool window, uint32_t start, uint32_t length) {
    paired_ = paired;
    window_ = window;
    window_start_ = start;
    window_len_ = length;
  }

 private:
  bool paired_ = false;
  bool window_ = false;
  uint32_t window_start_ = 0;
  uint32_t window_len_ = 0;
};

}  // namespace wiiarm
