#include "tape/rt/memory_plan.h"

#include <sys/mman.h>

#include <cstdlib>
#include <cstring>

namespace tape::rt {

namespace {
constexpr std::size_t align_up(std::size_t n, std::size_t a) { return (n + a - 1) & ~(a - 1); }
}  // namespace

void MemoryPlan::add_bytes(const char* name, std::size_t bytes) {
  if (count_ == kMaxEntries) {
    overflowed_ = true;
    return;
  }
  const std::size_t off = align_up(total_, kAlign);
  entries_[count_++] = Entry{name, bytes, off};
  total_ = off + bytes;
}

std::size_t MemoryPlan::bytes_with_prefix(const char* prefix) const {
  const std::size_t n = std::strlen(prefix);
  std::size_t sum = 0;
  for (std::size_t i = 0; i < count_; ++i)
    if (std::strncmp(entries_[i].name, prefix, n) == 0) sum += entries_[i].bytes;
  return sum;
}

void MemoryPlan::print(std::FILE* out) const {
  for (std::size_t i = 0; i < count_; ++i)
    std::fprintf(out, "  %-32s %12zu bytes\n", entries_[i].name, entries_[i].bytes);
  std::fprintf(out, "  %-32s %12zu bytes (%.2f MiB)%s\n", "total", total_,
               static_cast<double>(total_) / (1024.0 * 1024.0),
               overflowed_ ? " [plan overflowed: entries missing]" : "");
}

MemoryBlock::~MemoryBlock() {
  if (owned_) std::free(data_);
}

MemoryBlock::MemoryBlock(MemoryBlock&& o) noexcept
    : data_(o.data_), size_(o.size_), owned_(o.owned_) {
  o.data_ = nullptr;
  o.size_ = 0;
  o.owned_ = false;
}

MemoryBlock& MemoryBlock::operator=(MemoryBlock&& o) noexcept {
  if (this != &o) {
    if (owned_) std::free(data_);
    data_ = o.data_;
    size_ = o.size_;
    owned_ = o.owned_;
    o.data_ = nullptr;
    o.size_ = 0;
    o.owned_ = false;
  }
  return *this;
}

MemoryBlock MemoryBlock::allocate(std::size_t bytes) {
  MemoryBlock b;
  // A block of 2 MiB or more is 2 MiB-aligned and asks for transparent huge pages (where the
  // kernel refuses them it gets plain pages). Why: a first touch of a 4 KiB page costs ~8 µs on a
  // virtual machine like the desk's (a 100 MB block: 0.8 s of page faults against 0.02 s), and
  // the planner's map lookups, spread over tens of MB, miss the TLB less.
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  const std::size_t align = bytes >= kHuge ? kHuge : MemoryPlan::kAlign;
  const std::size_t n = align_up(bytes == 0 ? 1 : bytes, align);
  void* p = std::aligned_alloc(align, n);
  if (!p) return b;
#ifdef MADV_HUGEPAGE
  if (align == kHuge) (void)madvise(p, n, MADV_HUGEPAGE);
#endif
  std::memset(p, 0, n);  // prefault every page now, not in the first cycle
  b.data_ = p;
  b.size_ = n;
  b.owned_ = true;
  return b;
}

MemoryBlock MemoryBlock::wrap(void* mem, std::size_t bytes) {
  MemoryBlock b;
  if (reinterpret_cast<std::uintptr_t>(mem) % MemoryPlan::kAlign != 0) return b;
  b.data_ = mem;
  b.size_ = bytes;
  return b;
}

Carver::Carver(const MemoryPlan& plan, void* base, std::size_t size)
    : plan_(plan), base_(static_cast<unsigned char*>(base)), size_(size) {
  if (base_ == nullptr)
    std::snprintf(error_, sizeof error_, "memory plan: no memory block");
  else if (size_ < plan.total_bytes())
    std::snprintf(error_, sizeof error_, "memory plan: block of %zu bytes, plan needs %zu", size_,
                  plan.total_bytes());
  else if (plan.overflowed())
    std::snprintf(error_, sizeof error_, "memory plan: more than %zu pieces declared",
                  MemoryPlan::kMaxEntries);
}

void* Carver::take_bytes(const char* name, std::size_t bytes) {
  if (!ok()) return nullptr;
  if (next_ >= plan_.entry_count()) {
    std::snprintf(error_, sizeof error_, "memory plan: '%s' taken but never declared", name);
    return nullptr;
  }
  const MemoryPlan::Entry& e = plan_.entry(next_);
  if (std::strcmp(e.name, name) != 0 || e.bytes != bytes) {
    std::snprintf(error_, sizeof error_,
                  "memory plan: piece %zu taken as '%s' (%zu bytes), declared as '%s' (%zu bytes)",
                  next_, name, bytes, e.name, e.bytes);
    return nullptr;
  }
  ++next_;
  return base_ + e.offset;
}

}  // namespace tape::rt
