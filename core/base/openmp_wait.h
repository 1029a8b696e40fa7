#pragma once
// libgomp, the OpenMP runtime under Open3D (Poisson, normal estimation), keeps idle threads spinning
// between parallel regions unless OMP_WAIT_POLICY says otherwise, and reads that variable once, when
// it loads, before main. The Poisson solver opens thousands of short regions: on 2 cores with
// anything else running, the spinning took the sample's mesh stage from 3 s to 30-120 s.

namespace parallax {

// Call first thing in main (or from a static initialiser): when OMP_WAIT_POLICY is unset, sets it to
// PASSIVE and executes the program again, same pid, same arguments (read from /proc/self/cmdline).
// A user's own OMP_WAIT_POLICY is kept; a failed exec carries on as before.
void restartWithPassiveOpenMpWait();

}  // namespace parallax
