#pragma once
// Runs another program (no shell) and collects what it printed: the Slurm executor's sbatch,
// squeue and scancel.
#include <string>
#include <vector>

namespace parallax {

struct ProgramResult {
  int exit_code = -1;  // 127: the program could not be started
  std::string out, err;
};

ProgramResult runProgram(const std::vector<std::string>& argv);
// The program's full path found on PATH (empty when it is not there).
std::string findOnPath(const std::string& program);

}  // namespace parallax
