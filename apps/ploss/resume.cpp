// The --force / --resume rules that `ploss run` and `ploss decide` share (resume.hpp).
#include "resume.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string_view>

#include "interrupt.hpp"
#include "outputs.hpp"
#include "ploss/core/error.hpp"

namespace ploss::cli {

namespace fs = std::filesystem;

fs::path checkpoint_file(const fs::path& state) { return state / "checkpoint.bin"; }

OutDirState agree_on_out_dir(const Communicator& comm, const fs::path& dir, const std::string& out,
                             const std::function<OutDirState(bool has_checkpoint)>& prepare) {
  // Sent as "N" (afresh), "F" (finished) or "C" + the checkpoint's bytes.
  std::string sent = "N";
  agreed(
      comm,
      [&] {
        require_directory_or_absent(dir, out);
        const OutDirState s = prepare(fs::exists(checkpoint_file(dir / kStateDir)));
        sent = s.finished ? "F" : s.resumed() ? "C" + s.checkpoint : "N";
      },
      /*root_only=*/true);
  comm.broadcast(sent, 0);
  OutDirState s;
  s.finished = sent == "F";
  if (sent[0] == 'C') s.checkpoint = sent.substr(1);
  return s;
}

void check_force_resume(bool force, bool resume) {
  if (force && resume) throw Error("--force and --resume exclude each other");
}

bool finished_already(const fs::path& result, const RunConfig& cfg, const std::string& out, const char* noun) {
  if (!fs::exists(result)) return false;
  if (!same_config(result, cfg))
    throw Error(fmt::format("--resume: {} holds a finished {} of another configuration", out, noun));
  std::fprintf(stderr, "ploss: %s already holds the finished %s of this configuration; nothing to resume\n",
               out.c_str(), noun);
  return true;
}

void say_starting_afresh(const std::string& out) {
  std::fprintf(stderr, "ploss: %s holds no finished stage yet; starting from the beginning\n", out.c_str());
}

std::string read_checked_checkpoint(const fs::path& state, const std::string& out, const std::string& command_line,
                                    const char* noun, const std::function<void(const std::string& bytes)>& check) {
  const fs::path file = checkpoint_file(state);
  std::ifstream in(file, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (!in) throw Error(fmt::format("--resume {}: cannot read {}", out, file.string()));
  std::string held = bytes.str();
  try {
    check(held);
  } catch (const Error& e) {
    std::string why = e.what();
    if (std::string_view(why).starts_with("checkpoint: ")) why = fmt::format("{}: {}", file.string(), why.substr(12));
    throw Error(fmt::format("--resume {}: {}\nnothing in {} was changed; to start this {} afresh instead:\n  {}", out,
                            why, out, noun, force_command(command_line)));
  }
  return held;
}

void make_state_dir(const fs::path& state, const std::string& out, const std::string& resolved_toml) {
  std::error_code ec;
  fs::create_directories(state, ec);
  if (ec) throw Error(fmt::format("--out {}: cannot create the directory: {}", out, ec.message()));
  {
    const fs::path probe = state / ".write-test";
    std::ofstream t(probe);
    if (!t) throw Error(fmt::format("--out {}: the directory is not writable", out));
    t.close();
    fs::remove(probe);
  }
  write_file_atomic(state / "config.toml", resolved_toml);
}

void write_checkpoint(const Communicator& comm, const fs::path& state, const std::function<std::string()>& bytes) {
  agreed(
      comm, [&] { write_file_atomic(checkpoint_file(state), bytes()); }, /*root_only=*/true);
}

std::string resume_command(const std::string& command_line, bool resumed) {
  if (resumed) return command_line;
  std::string c = command_line;
  if (const auto at = c.find(" --force"); at != std::string::npos) return c.replace(at, 8, " --resume");
  return c + " --resume";
}

void report_interrupted(const char* what, int sig, const std::string& kept, const std::string& again, int ranks) {
  std::fprintf(stderr, "ploss: %s (%s); %s; continue with:\n  %s%s\n", what, Interrupts::name(sig), kept.c_str(),
               ranks > 1 ? "mpirun -np K " : "", again.c_str());
}

}  // namespace ploss::cli
