// Counting allocation hooks (the tape_alloc_hooks target). Linked into test binaries and the desk
// tool only, never into the flight daemon. Replaces every global operator new/delete and, outside
// AddressSanitizer builds, interposes the malloc family (glibc supports replacing malloc this way
// and exports __libc_malloc & co. for the replacement to forward to).
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <atomic>

#include <unistd.h>

#include "tape/rt/alloc_guard.h"  // TAPE_HAS_ASAN

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

namespace {

// Plain thread-locals with the initial-exec model: no constructor and no lazy TLS allocation, so a
// counter can be touched from inside malloc itself.
#define TAPE_TLS __attribute__((tls_model("initial-exec"))) thread_local
TAPE_TLS std::uint64_t t_allocs;
TAPE_TLS std::uint64_t t_frees;
TAPE_TLS std::uint64_t t_bytes;
TAPE_TLS int t_guard_depth;
TAPE_TLS int t_abort;
TAPE_TLS std::size_t t_first_size;

std::atomic<std::uint64_t> g_allocs{0};
std::atomic<std::uint64_t> g_frees{0};
std::atomic<std::uint64_t> g_bytes{0};

inline void count_alloc(std::size_t n) {
  ++t_allocs;
  t_bytes += n;
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  g_bytes.fetch_add(n, std::memory_order_relaxed);
  if (t_guard_depth > 0) {
    if (t_first_size == 0) t_first_size = n ? n : 1;
    if (t_abort) {
      static const char msg[] = "tape: heap allocation inside an AllocGuard (TAPE_ALLOC_ABORT=1)\n";
      (void)!write(2, msg, sizeof msg - 1);
      std::abort();
    }
  }
}
inline void count_free(void* p) {
  if (p) {
    ++t_frees;
    g_frees.fetch_add(1, std::memory_order_relaxed);
  }
}

#if TAPE_HAS_ASAN
// ASan owns the malloc family; operator new goes through it.
inline void* raw_malloc(std::size_t n) { return std::malloc(n); }
inline void* raw_memalign(std::size_t a, std::size_t n) { return std::aligned_alloc(a, (n + a - 1) / a * a); }
inline void raw_free(void* p) { std::free(p); }
#else
inline void* raw_malloc(std::size_t n) { return __libc_malloc(n); }
inline void* raw_memalign(std::size_t a, std::size_t n) { return __libc_memalign(a, n); }
inline void raw_free(void* p) { __libc_free(p); }
#endif

void* new_impl(std::size_t n) {
  count_alloc(n);
  void* p = raw_malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
void* new_aligned_impl(std::size_t n, std::size_t a) {
  count_alloc(n);
  void* p = raw_memalign(a, n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
void* new_nothrow(std::size_t n) noexcept {
  count_alloc(n);
  return raw_malloc(n ? n : 1);
}
void* new_aligned_nothrow(std::size_t n, std::size_t a) noexcept {
  count_alloc(n);
  return raw_memalign(a, n ? n : 1);
}
void delete_impl(void* p) noexcept {
  count_free(p);
  raw_free(p);
}

}  // namespace

extern "C" {
void tape_alloc_hooks_thread(std::uint64_t* a, std::uint64_t* f, std::uint64_t* b) {
  *a = t_allocs;
  *f = t_frees;
  *b = t_bytes;
}
void tape_alloc_hooks_process(std::uint64_t* a, std::uint64_t* f, std::uint64_t* b) {
  *a = g_allocs.load(std::memory_order_relaxed);
  *f = g_frees.load(std::memory_order_relaxed);
  *b = g_bytes.load(std::memory_order_relaxed);
}
void tape_alloc_hooks_guard(int delta, int abort_on_alloc) {
  if (delta > 0) {
    if (t_guard_depth == 0) t_first_size = 0;
    ++t_guard_depth;
    if (abort_on_alloc) t_abort = 1;
  } else if (t_guard_depth > 0) {
    if (--t_guard_depth == 0) t_abort = 0;
  }
}
std::size_t tape_alloc_hooks_first_size() { return t_first_size; }
}

void* operator new(std::size_t n) { return new_impl(n); }
void* operator new[](std::size_t n) { return new_impl(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return new_nothrow(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return new_nothrow(n); }
void* operator new(std::size_t n, std::align_val_t a) { return new_aligned_impl(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return new_aligned_impl(n, static_cast<std::size_t>(a)); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return new_aligned_nothrow(n, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return new_aligned_nothrow(n, static_cast<std::size_t>(a));
}
void operator delete(void* p) noexcept { delete_impl(p); }
void operator delete[](void* p) noexcept { delete_impl(p); }
void operator delete(void* p, std::size_t) noexcept { delete_impl(p); }
void operator delete[](void* p, std::size_t) noexcept { delete_impl(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { delete_impl(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { delete_impl(p); }
void operator delete(void* p, std::align_val_t) noexcept { delete_impl(p); }
void operator delete[](void* p, std::align_val_t) noexcept { delete_impl(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { delete_impl(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { delete_impl(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { delete_impl(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { delete_impl(p); }

#if !TAPE_HAS_ASAN
extern "C" {
void* malloc(std::size_t n) noexcept {
  count_alloc(n);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  count_alloc(n * size);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) noexcept {
  count_alloc(n);
  if (p) count_free(p);
  return __libc_realloc(p, n);
}
void free(void* p) noexcept {
  count_free(p);
  __libc_free(p);
}
void* memalign(std::size_t a, std::size_t n) noexcept {
  count_alloc(n);
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) noexcept {
  count_alloc(n);
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) noexcept {
  if (a < sizeof(void*) || (a & (a - 1)) != 0) return EINVAL;
  count_alloc(n);
  void* p = __libc_memalign(a, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(std::size_t n) noexcept {
  count_alloc(n);
  return __libc_memalign(static_cast<std::size_t>(sysconf(_SC_PAGESIZE)), n);
}
}
#endif
