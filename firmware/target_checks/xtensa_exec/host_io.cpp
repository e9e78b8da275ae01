// The host side of scenario_io.h: the same scenarios, built for x86 with the
// same libm (newlib's float code), print to stdout for the comparison.
#include <cstdio>
#include <cstdlib>

extern "C" {
void harness_write(const char* buf, int len) { std::fwrite(buf, 1, static_cast<size_t>(len), stdout); }
void harness_mark_begin() {}
void harness_mark_end() {}
[[noreturn]] void harness_fail(const char* what) {
  std::printf("FAIL %s\n", what);
  std::exit(4);
}
int harness_scenarios();
}

int main() { return harness_scenarios(); }
