// Writing a command's output files: the file is written through `body(std::ostream&)`; its path
// is printed on stdout when it was written whole, else `command` reports on stderr which file
// could not be written.
#ifndef SERVER_CLI_OUTPUT_FILE_H_
#define SERVER_CLI_OUTPUT_FILE_H_

#include <fstream>
#include <iostream>
#include <string>

namespace scalestudy {

template <typename Body>
bool WriteOutputFile(const std::string& command, const std::string& path, Body&& body) {
  std::ofstream out(path, std::ios::binary);
  body(out);
  out.close();
  if (!out) {
    std::cerr << command << ": cannot write " << path << "\n";
    return false;
  }
  std::cout << path << "\n";
  return true;
}

}  // namespace scalestudy

#endif  // SERVER_CLI_OUTPUT_FILE_H_
