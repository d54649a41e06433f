// The CPU time this process has used, as the kernel counts it
// (getrusage(RUSAGE_SELF): every thread, the living and the joined): the
// daemon's server.stats cpu_s, and sigmactl load's own cost beside it.
#pragma once

namespace sigmad {

struct ProcessCpu {
  double user_s = 0.0;    // in user mode, seconds since the process started
  double system_s = 0.0;  // in the kernel on its behalf
  double total_s() const { return user_s + system_s; }
};

// Zeros when the kernel does not say.
ProcessCpu ProcessCpuTime();

}  // namespace sigmad
