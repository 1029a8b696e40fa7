#pragma once
// The C library's allocator, set for this program's way of using memory. Image pyramids, depth
// maps and descriptor blocks are buffers of megabytes, allocated and freed again for every photo.
// With glibc's defaults each thread gets its own arena, whose heaps are unmapped when they empty,
// so every photo's buffers are fresh pages, and each first touch of a 4 KB page is a page fault.
// On virtual machines a fault is dear: a photo set's sparse run can spend a quarter of its CPU time
// in the kernel (docs/benchmarks.md, "Memory and page faults").
//
// So, before any library starts (from the executable's .preinit_array): one arena for every
// thread (each thread keeps its own cache of small blocks, so they rarely wait for each other), the
// heap reserved ahead in one piece and marked for transparent huge pages (2 MB pages: a 5 MB buffer
// is three faults instead of 1,200) except on a virtual machine whose host takes back the guest's
// free memory where the first touch of a huge page, timed once at the start, costs more than that
// of the small pages it replaces (it may wait for the host: memory_tuning.cpp), every block
// from the heap (none mapped on its own), and kept rather than given back after every photo. Skipped
// under a sanitizer (it brings its own allocator), when the address space is limited (ulimit -v:
// a reservation would count against it), or when PARALLAX_DEFAULT_MALLOC is set.

#include <string>

namespace parallax {

// What the program does after a stage: a batch run goes on to the next stage, which reuses what the
// last one freed (handing it back and faulting it in again costs a sparse run some 7 %), then ends; an interactive program waits for its user holding whatever it kept.
enum class ProcessLife { Batch, Interactive };

// Links the tuning into the program (call it first thing in main); the work itself has run by
// then, from .preinit_array. Returns whether the tuning is in effect.
bool tuneMemoryAllocator(ProcessLife life);

// Whether the heap's reservation is marked for transparent huge pages (the tuning in effect, and
// huge pages chosen; PARALLAX_HUGE_PAGES=1 or 0 forces the choice).
bool hugePagesInUse();

// One line for the log: what was reserved, in which pages, and why.
std::string memoryTuningSummary();

// After a stage, in an interactive program: hands free memory back to the system, and reserves
// the heap again. Does nothing in a batch program.
void releaseFreeMemory();

}  // namespace parallax
