// Deliberate bug: two threads write one plain int without synchronisation. Registered under
// the tsan preset to pass only when ThreadSanitizer reports the data race.
#include <cstdio>
#include <thread>

namespace {
int counter = 0;  // NOLINT: the race is the point
void bump() {
  for (int i = 0; i < 100000; ++i) ++counter;
}
}  // namespace

int main() {
  std::thread a(bump);
  std::thread b(bump);
  a.join();
  b.join();
  std::printf("%d\n", counter);
  return 0;
}
