#include "run_cli.h"

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <system_error>

#include <unistd.h>

#include "cli_parsing.h"
#include "dexsynth/core/error.h"
#include "dexsynth/io/grasp_file.h"

namespace dexsynth::cli {

namespace {
std::vector<std::string>& arguments_given() {
  static std::vector<std::string> arguments;
  return arguments;
}
}  // namespace

const std::vector<std::string>& command_line() { return arguments_given(); }

void run_learning_program(std::vector<std::string> arguments, const std::string& what) {
  std::error_code failed;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", failed);
  const std::filesystem::path program = self.parent_path() / "dexsynth-learn";
  require_input(!failed && std::filesystem::exists(program),
                what + " needs dexsynth-learn beside " + self.string() +
                    ", which a build with libtorch makes (apt install libtorch-dev libopenblas-dev, then "
                    "cmake -DDEXSYNTH_WITH_TORCH=ON; docs/LEARNING.md)");
  std::vector<char*> argv;
  for (std::string& argument : arguments) argv.push_back(argument.data());
  argv.push_back(nullptr);
  std::cout.flush();
  ::execv(program.c_str(), argv.data());
  throw std::system_error(errno, std::generic_category(), "cannot run " + program.string());
}

int run_cli(CLI::App& app, int argc, char** argv) {
  arguments_given().assign(argv, argv + argc);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    // --help and --version end here with status 0; a malformed command line with 2 (CLI11's own codes,
    // 104 to 114, say nothing a caller can rely on).
    return app.exit(error) == 0 ? 0 : 2;
  } catch (const UsageError& error) {
    std::cerr << "dexsynth: error: " << error.what() << "\n";
    return 2;
  } catch (const InputError& error) {
    std::cerr << "dexsynth: error: " << error.what() << "\n";
    return 1;
  } catch (const std::system_error& error) {
    // The system refused (a full disk, an I/O error): the run failed, the program did not.
    std::cerr << "dexsynth: error: " << error.what() << "\n";
    if (hdf5_close_failed()) {
      // HDF5's exit handler would crash on the file that failed to close (see hdf5_close_failed).
      std::cout.flush();
      std::cerr.flush();
      std::_Exit(1);
    }
    return 1;
  } catch (const std::exception& error) {
    std::cerr << "dexsynth: internal error: " << error.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace dexsynth::cli
