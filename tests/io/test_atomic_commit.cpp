// commit_together(): the previous complete output set survives every failing step and every hard
// kill; rename errors carry the system's reason; temporaries are registered for signal cleanup.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "kinfuse/errors.hpp"
#include "kinfuse_core/atomic_file.hpp"

namespace kinfuse::core {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void put(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

class AtomicCommit : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("kinfuse_io_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::vector<fs::path> targets() const {
    return {dir_ / "run_estimates.csv", dir_ / "run.mot", dir_ / "run.sto"};
  }
  /// Every regular file in the folder: name -> content.
  std::map<std::string, std::string> contents() const {
    std::map<std::string, std::string> m;
    for (const auto& e : fs::directory_iterator(dir_)) {
      if (e.is_regular_file()) m[e.path().filename().string()] = slurp(e.path());
    }
    return m;
  }
  void write_old_set() {
    for (std::size_t i = 0; i < 3; ++i) put(targets()[i], "old" + std::to_string(i));
  }
  /// Opens the new set (content new0..new2) and commits it with `faults`.
  void commit_new_set(const CommitFaults* faults) {
    std::vector<std::unique_ptr<AtomicFile>> files;
    std::vector<AtomicFile*> raw;
    for (std::size_t i = 0; i < 3; ++i) {
      files.push_back(std::make_unique<AtomicFile>(targets()[i]));
      std::fputs(("new" + std::to_string(i)).c_str(), files.back()->stream());
      raw.push_back(files.back().get());
    }
    commit_together(raw, faults);
  }
  fs::path dir_;
};

TEST_F(AtomicCommit, NewSetReplacesOldSetAndNothingElseIsLeft) {
  write_old_set();
  commit_new_set(nullptr);
  const auto m = contents();
  ASSERT_EQ(m.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(m.at(targets()[i].filename().string()), "new" + std::to_string(i));
  }
}

TEST_F(AtomicCommit, EveryFailingStepLeavesTheOldSetExactlyAndNamesTheReason) {
  for (CommitStep step : {CommitStep::kClose, CommitStep::kMoveAside, CommitStep::kMoveIn}) {
    for (std::size_t at = 0; at < 3; ++at) {
      SCOPED_TRACE("step " + std::to_string(static_cast<int>(step)) + " file " +
                   std::to_string(at));
      fs::remove_all(dir_);
      fs::create_directories(dir_);
      write_old_set();
      CommitFaults faults{
          [&](CommitStep s, std::size_t i) { return s == step && i == at ? EIO : 0; }};
      try {
        commit_new_set(&faults);
        ADD_FAILURE() << "no error";
      } catch (const DataError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(std::strerror(EIO)), std::string::npos) << what;
        EXPECT_EQ(what.find(": Success"), std::string::npos) << what;
      }
      const auto m = contents();
      ASSERT_EQ(m.size(), 3u) << "only the old set is left";
      for (std::size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(m.at(targets()[i].filename().string()), "old" + std::to_string(i));
      }
    }
  }
}

TEST_F(AtomicCommit, FailureAfterAPartialOldSetRemovesTheNewFilesThatHadNoPredecessor) {
  put(targets()[0], "old0");  // only the first existed
  CommitFaults faults{
      [](CommitStep s, std::size_t i) { return s == CommitStep::kMoveIn && i == 2 ? ENOSPC : 0; }};
  EXPECT_THROW(commit_new_set(&faults), DataError);
  const auto m = contents();
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m.at("run_estimates.csv"), "old0");
}

TEST_F(AtomicCommit, StoBeingADirectoryKeepsTheOldMotAndCsvAndSaysIsADirectory) {
  put(targets()[0], "old0");
  put(targets()[1], "old1");
  fs::create_directory(targets()[2]);
  try {
    commit_new_set(nullptr);
    FAIL() << "no error";
  } catch (const DataError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(std::strerror(EISDIR)), std::string::npos) << what;
    EXPECT_NE(what.find("run.sto"), std::string::npos) << what;
  }
  const auto m = contents();
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m.at("run_estimates.csv"), "old0");
  EXPECT_EQ(m.at("run.mot"), "old1");
  EXPECT_TRUE(fs::is_directory(targets()[2]));
}

TEST_F(AtomicCommit, SingleFileRenameErrorCarriesTheSystemReasonNotSuccess) {
  fs::create_directory(dir_ / "x.csv");
  fs::create_directory(dir_ / "x.csv" / "inside");  // a non-empty directory as target
  AtomicFile f(dir_ / "x.csv");
  std::fputs("data", f.stream());
  try {
    f.commit();
    FAIL() << "no error";
  } catch (const DataError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find(": Success"), std::string::npos) << what;
    EXPECT_NE(what.find(std::strerror(EISDIR)), std::string::npos) << what;
  }
  EXPECT_EQ(contents().size(), 0u);  // the temporary is gone
}

TEST_F(AtomicCommit, HardKillAtAnyStepLeavesTheOldOrTheNewSetCompleteOnDisk) {
  // The child is killed (_exit, no unwinding) just before each step; whatever the step, every old
  // file's content and every new file's content is still in some file of the folder.
  for (CommitStep step :
       {CommitStep::kClose, CommitStep::kMoveAside, CommitStep::kMoveIn, CommitStep::kRemoveOld}) {
    for (std::size_t at = 0; at < 3; ++at) {
      SCOPED_TRACE("step " + std::to_string(static_cast<int>(step)) + " file " +
                   std::to_string(at));
      fs::remove_all(dir_);
      fs::create_directories(dir_);
      write_old_set();
      const pid_t pid = ::fork();
      ASSERT_GE(pid, 0);
      if (pid == 0) {
        CommitFaults faults{[&](CommitStep s, std::size_t i) {
          if (s == step && i == at) ::_exit(0);
          return 0;
        }};
        try {
          commit_new_set(&faults);
        } catch (...) {
          ::_exit(3);
        }
        ::_exit(4);
      }
      int status = 0;
      ::waitpid(pid, &status, 0);
      ASSERT_TRUE(WIFEXITED(status));
      ASSERT_EQ(WEXITSTATUS(status), 0);
      std::map<std::string, int> seen;
      for (const auto& [name, text] : contents()) ++seen[text];
      bool old_complete = true, new_complete = true;
      for (int i = 0; i < 3; ++i) {
        old_complete = old_complete && seen.count("old" + std::to_string(i));
        // The new content is complete once closed; before kClose of file i it may be buffered.
        new_complete = new_complete && seen.count("new" + std::to_string(i));
      }
      EXPECT_TRUE(old_complete || new_complete);
      if (step != CommitStep::kClose) {
        EXPECT_TRUE(new_complete);
      }
      if (step != CommitStep::kRemoveOld) {
        EXPECT_TRUE(old_complete);
      }
      // And under the target names, either the old set is untouched or the new set is complete
      // wherever the commit had got to: the targets never hold a mixture with a missing old file.
      if (step == CommitStep::kRemoveOld) {
        for (std::size_t i = 0; i < 3; ++i)
          EXPECT_EQ(slurp(targets()[i]), "new" + std::to_string(i));
      }
    }
  }
}

TEST_F(AtomicCommit, TemporariesAreRegisteredForSignalCleanupUntilCommittedOrDiscarded) {
  const std::size_t before = temp_registry::count();
  {
    AtomicFile a(dir_ / "a.txt");
    AtomicFile b(dir_ / "b.txt");
    EXPECT_EQ(temp_registry::count(), before + 2);
    a.commit();
    EXPECT_EQ(temp_registry::count(), before + 1);
    // What a signal handler does: unlink every registered temporary.
    temp_registry::unlink_all();
    EXPECT_FALSE(fs::exists(b.temporary()));
    EXPECT_TRUE(fs::exists(dir_ / "a.txt"));
  }
  EXPECT_EQ(temp_registry::count(), before);
}

}  // namespace
}  // namespace kinfuse::core
