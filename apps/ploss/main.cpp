// The ploss command-line tool: a thin layer that maps flags to the library's parameter structs.
// Exit status: 0 success, 2 bad usage or input, 1 any other failure.
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <exception>

#include "ploss/core/error.hpp"
#include "ploss/core/version.hpp"

namespace {

constexpr const char* kDescription =
    "ploss: simplified decision making under uncertainty with online guarantees.\n"
    "Plans with n < N particles and says online, from the simplified problem alone, how likely the\n"
    "simplification is to cost more than Delta (PLoss, PbLoss and beta(Delta); Zhitnikov & Indelman).";

constexpr const char* kFooter =
    "\nExamples:\n"
    "  ploss --version\n"
    "  ploss --help\n"
    "\nThe library and its examples are ready (see README.md); the `run` and `plot` commands of\n"
    "the experiment pipeline are not part of this version yet.";

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{kDescription, "ploss"};
  app.footer(kFooter);
  app.set_version_flag("-V,--version", fmt::format("ploss {} (git {})", ploss::kVersion, ploss::kGitRevision),
                       "Print the version and exit");
  app.require_subcommand(0);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  try {
    fmt::print("{}", app.help());
    return 0;
  } catch (const ploss::Error& e) {
    fmt::print(stderr, "ploss: error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "ploss: internal error: {}\n", e.what());
    return 1;
  }
}
