// Deliberate bug: a heap read after free. Registered under the asan preset to pass only when
// AddressSanitizer reports it, so a build in which the sanitizer is not live fails CI.
#include <cstdio>

int main() {
  auto* values = new int[4]{1, 2, 3, 4};
  delete[] values;
  const volatile int* stale = values;
  std::printf("%d\n", stale[1]);  // heap-use-after-free
  return 0;
}
