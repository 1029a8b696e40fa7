#pragma once
// libgomp, the OpenMP runtime under Open3D (Poisson, normal estimation), keeps idle threads spinning
// between parallel regions unless OMP_WAIT_POLICY says otherwise, and reads that variable once, when
// it loads, before main. The Poisson solver opens thousands of short regions: on 2 cores with
// anything else running, the spinning took the sample's mesh stage from 3 s to 30-120 s.

namespace parallax {

// An executable that links this sets OMP_WAIT_POLICY=PASSIVE (when unset) from .preinit_array, before
// any library's initialiser runs: no second start. Call this first thing in main (or from a static
// initialiser): it links that in, and, should the variable still be unset, sets it and executes the
// program again, same pid, same arguments (read from /proc/self/cmdline). A user's own value is
// kept; a failed exec carries on as before.
void restartWithPassiveOpenMpWait();

}  // namespace parallax
