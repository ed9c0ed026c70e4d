// ThreadSanitizer build only (CMakeLists.txt adds it to every target of the tsan preset).
// Fast DDS 2.9 locks its timed mutexes with pthread_mutex_clocklock, which gcc 12's libtsan does
// not intercept: TSan then sees each unlock without its lock and reports "unlock of an unlocked
// mutex" and races on everything those mutexes guard. This definition in the executable takes
// the place of glibc's (the dynamic linker binds libfastrtps's reference to it) and forwards to
// pthread_mutex_timedlock, which libtsan does intercept, with the deadline moved from the given
// clock to CLOCK_REALTIME. Release builds never contain it.
#include <pthread.h>
#include <time.h>

extern "C" int pthread_mutex_clocklock(pthread_mutex_t* mutex, clockid_t clock,
                                       const struct timespec* deadline) {
  if (clock == CLOCK_REALTIME) return pthread_mutex_timedlock(mutex, deadline);
  timespec now{};
  timespec real{};
  clock_gettime(clock, &now);
  clock_gettime(CLOCK_REALTIME, &real);
  long long left_ns = (static_cast<long long>(deadline->tv_sec) - now.tv_sec) * 1000000000LL +
                      (deadline->tv_nsec - now.tv_nsec);
  if (left_ns < 0) left_ns = 0;
  const long long at_ns =
      static_cast<long long>(real.tv_sec) * 1000000000LL + real.tv_nsec + left_ns;
  const timespec at{static_cast<time_t>(at_ns / 1000000000LL),
                    static_cast<long>(at_ns % 1000000000LL)};
  return pthread_mutex_timedlock(mutex, &at);
}
