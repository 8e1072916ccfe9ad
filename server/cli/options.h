// Command-line parsing shared by the subcommands.
#ifndef SERVER_CLI_OPTIONS_H_
#define SERVER_CLI_OPTIONS_H_

#include <boost/program_options.hpp>
#include <iostream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace scalestudy {

// Parses args into vm. Returns an exit code when the command should stop now: 0 after printing
// --help (with `usage` first, if any), 2 after printing a parse error prefixed by `command`.
inline std::optional<int> ParseOptions(const std::vector<std::string>& args,
                                       const boost::program_options::options_description& options,
                                       boost::program_options::variables_map& vm,
                                       const std::string& command, const std::string& usage = "") {
  namespace po = boost::program_options;
  try {
    po::store(po::command_line_parser(args).options(options).run(), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << command << ": " << e.what() << "\n";
    return 2;
  }
  if (vm.count("help")) {
    std::cout << usage << options << "\n";
    return 0;
  }
  return std::nullopt;
}

// Prints "scalestudy <command>: <message>" on stderr, then `usage` if given, and returns
// `exit_code`: 1 when the command failed, 2 when it was used wrongly.
inline int CommandError(std::string_view command, const std::string& message, int exit_code = 1,
                        std::string_view usage = "") {
  std::cerr << "scalestudy " << command << ": " << message << "\n" << usage;
  return exit_code;
}

}  // namespace scalestudy

#endif  // SERVER_CLI_OPTIONS_H_
