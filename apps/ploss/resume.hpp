#pragma once
// The output directory's state and the --force / --resume rules that `ploss run` and `ploss
// decide` share (their own rules, which files a command owns and what DIR may hold besides, stay
// in run.cpp and decide.cpp). Everything here runs on rank 0, inside the setup step that decides
// what DIR holds before anything in DIR changes (docs/ROBUSTNESS.md "Damaged checkpoints").
#include <filesystem>
#include <functional>
#include <string>

#include "ploss/config/config.hpp"
#include "ploss/core/communicator.hpp"

namespace ploss::cli {

// DIR/.ploss/checkpoint.bin: the checkpoint of an interrupted command.
std::filesystem::path checkpoint_file(const std::filesystem::path& state);

// What a command's output directory holds for it, decided on rank 0 before anything in DIR
// changes and sent to every rank.
struct OutDirState {
  bool finished = false;   // DIR holds the finished result of this configuration: nothing to do
  std::string checkpoint;  // the checked checkpoint to resume from (a sealed one is never empty); empty: afresh
  bool resumed() const { return !checkpoint.empty(); }
};

// Rank 0 checks that DIR is a directory or absent, then runs prepare(whether DIR/.ploss holds a
// checkpoint), which applies the command's rules and makes DIR/.ploss; an Error there stops every
// rank with it (agreed). Its outcome is sent to every rank.
OutDirState agree_on_out_dir(const Communicator& comm, const std::filesystem::path& dir, const std::string& out,
                             const std::function<OutDirState(bool has_checkpoint)>& prepare);

// Throws Error when both flags are given: they exclude each other.
void check_force_resume(bool force, bool resume);

// --resume on a DIR without a checkpoint: whether `result` (summary.json, decision.json) is there.
// If it is this configuration's, says so on stderr ("already holds the finished <noun> of this
// configuration; nothing to resume") and returns true; if another's, throws Error; absent: false.
bool finished_already(const std::filesystem::path& result, const RunConfig& cfg, const std::string& out,
                      const char* noun);

// --resume on a DIR stopped before its first checkpoint: says so on stderr (the command starts
// from the beginning, so that a batch script may always say --resume).
void say_starting_afresh(const std::string& out);

// The checkpoint's bytes, read and checked whole by `check` before anything in DIR changes.
// `check` throws Error naming what is wrong; an Error of a checkpoint reader ("checkpoint: why")
// is told as "DIR/.ploss/checkpoint.bin: why". Throws Error "--resume OUT: <what is wrong>" and
// that nothing in OUT was changed, with the command that starts this <noun> afresh (--force).
std::string read_checked_checkpoint(const std::filesystem::path& state, const std::string& out,
                                    const std::string& command_line, const char* noun,
                                    const std::function<void(const std::string& bytes)>& check);

// DIR/.ploss, made and checked writable, with the resolved configuration in config.toml.
void make_state_dir(const std::filesystem::path& state, const std::string& out, const std::string& resolved_toml);

// Rank 0 writes the checkpoint's bytes atomically; a failure to write stops every rank.
void write_checkpoint(const Communicator& comm, const std::filesystem::path& state,
                      const std::function<std::string()>& bytes);

// The command that continues an interrupted one: itself when it resumed already, else with
// --resume in place of --force, or added.
std::string resume_command(const std::string& command_line, bool resumed);

// Rank 0's message when a command was interrupted by signal `sig`: "ploss: <what> (SIGNAL);
// <kept>; continue with:" and the command that continues it (under mpirun with several ranks).
void report_interrupted(const char* what, int sig, const std::string& kept, const std::string& again, int ranks);

}  // namespace ploss::cli
