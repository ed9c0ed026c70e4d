// Deliberate bug: signed integer overflow. Registered under the asan preset (which includes
// UndefinedBehaviorSanitizer) to pass only when UBSan reports it.
#include <climits>
#include <cstdio>

int main() {
  volatile int largest = INT_MAX;
  const int overflowed = largest + 1;  // undefined behaviour
  std::printf("%d\n", overflowed);
  return 0;
}
