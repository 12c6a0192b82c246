#include "run_cli.h"

#include <cstdlib>
#include <iostream>
#include <system_error>

#include "cli_parsing.h"
#include "dexsynth/core/error.h"
#include "dexsynth/io/grasp_file.h"

namespace dexsynth::cli {

int run_cli(CLI::App& app, int argc, char** argv) {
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
