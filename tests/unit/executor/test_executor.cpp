#include <gtest/gtest.h>

#include <atomic>
#include <mutex>

#include "base/atomic_file.h"
#include "base/error.h"
#include "pipeline/executor.h"
#include "project/project.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

TEST(Executor, LocalRunsEveryUnfinishedTaskOnceAndKeepsFinishedOnes) {
  TempDir dir("tasks");
  fs::create_directories(dir / "imgs");
  const Project p = Project::create(dir / "p", dir / "imgs");
  TaskPlan plan{"features", 10, {{"what", "test"}}};
  std::atomic<int> runs{0};
  const auto output = [&](size_t i) { return taskOutput(p, "features", i, ".txt"); };
  const TaskFunction write = [&](size_t i, const Progress&) {
    ++runs;
    writeTextAtomic(output(i), std::to_string(i * i));
  };
  // A first run that fails at task 7 (its record is not written), as a kill would leave it.
  const TaskFunction failing = [&](size_t i, const Progress& pr) {
    if (i == 7) throw Error("task 7", "failed");
    write(i, pr);
  };
  EXPECT_THROW(runTasks(p, plan, failing, output, Progress()), Error);
  const int first = runs.load();
  EXPECT_GE(first, 1);
  runs = 0;
  runTasks(p, plan, write, output, Progress());
  EXPECT_EQ(runs.load(), 10 - first) << "finished tasks are kept";
  for (size_t i = 0; i < 10; ++i) EXPECT_EQ(readTextFile(output(i)), std::to_string(i * i));
  // Another plan (other inputs): every task runs again.
  runs = 0;
  plan.data["what"] = "changed";
  runTasks(p, plan, write, output, Progress());
  EXPECT_EQ(runs.load(), 10);
  clearTasks(p, "features");
  EXPECT_FALSE(fs::exists(p.dir() / "tasks"));
}

TEST(Executor, AChainRunsEachPlanOnlyAfterEveryTaskOfTheOneBefore) {
  TempDir dir("chain");
  fs::create_directories(dir / "imgs");
  const Project p = Project::create(dir / "p", dir / "imgs");
  std::mutex m;
  std::vector<std::string> order;
  std::vector<ChainedPlan> chain(2);
  for (size_t k = 0; k < 2; ++k) {
    ChainedPlan& c = chain[k];
    c.plan = TaskPlan{k == 0 ? "dense.first" : "dense.second", 6, {{"k", k}}};
    c.output = [&p, k](size_t i) { return taskOutput(p, k == 0 ? "dense.first" : "dense.second", i, ".txt"); };
    c.local = [&, k](size_t i, const Progress&) {
      if (k == 1)  // the second plan's tasks read every output of the first
        for (size_t j = 0; j < 6; ++j) EXPECT_TRUE(fs::exists(chain[0].output(j))) << "task " << j << " of the first plan";
      writeTextAtomic(chain[k].output(i), "x");
      std::lock_guard<std::mutex> lock(m);
      order.push_back(std::to_string(k));
    };
    c.on_finished = [&, k] {
      std::lock_guard<std::mutex> lock(m);
      order.push_back("end" + std::to_string(k));
    };
  }
  runTaskChain(p, chain, Progress());
  ASSERT_EQ(order.size(), 14u);
  EXPECT_EQ(order[6], "end0");
  EXPECT_EQ(order[13], "end1");
  for (size_t i = 0; i < 6; ++i) EXPECT_EQ(order[i], "0");
  clearTasks(p, "dense");
  EXPECT_FALSE(fs::exists(p.dir() / "tasks")) << "both phases' plans go with their stage";
}

