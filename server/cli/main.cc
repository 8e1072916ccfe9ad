#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.h"

namespace {

constexpr char kUsage[] =
    "usage: scalestudy <command> [options]\n"
    "\n"
    "commands:\n"
    "  simulate   the paper's simulation protocol, or a study protocol (--protocol), with "
    "simulated users\n"
    "  envs       generate the driver or Fetch trajectory set (envs generate --help)\n"
    "  render     render a generated set's videos with ffmpeg\n"
    "  media      check a folder of clips, or prepare a lab's own clips for the web\n"
    "  migrate    create or upgrade a study database (SQLite file or PostgreSQL)\n"
    "  check-protocol  validate study protocol files\n"
    "  serve      run a study: participant pages, JSON API and videos\n"
    "  bot        simulated participants playing a running study over HTTP\n"
    "  export     a study database's data as CSV or JSON files\n"
    "  analyze    the paper's measures, t-tests, figures and an HTML report\n"
    "  backup     a consistent copy of a study database while it is served\n"
    "  copy-db    move a study to another database (e.g. SQLite to PostgreSQL)\n"
    "  accounts   experimenter accounts and their roles in studies (accounts --help)\n"
    "\n"
    "Run 'scalestudy <command> --help' for a command's options.\n";

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << kUsage;
    return 2;
  }
  const std::string command = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  if (command == "simulate") return scalestudy::SimulateCommand(args);
  if (command == "envs") return scalestudy::EnvsCommand(args);
  if (command == "render") return scalestudy::RenderCommand(args);
  if (command == "media") return scalestudy::MediaCommand(args);
  if (command == "migrate") return scalestudy::MigrateCommand(args);
  if (command == "check-protocol") return scalestudy::CheckProtocolCommand(args);
  if (command == "serve") return scalestudy::ServeCommand(args);
  if (command == "bot") return scalestudy::BotCommand(args);
  if (command == "export") return scalestudy::ExportCommand(args);
  if (command == "analyze") return scalestudy::AnalyzeCommand(args);
  if (command == "backup") return scalestudy::BackupCommand(args);
  if (command == "copy-db") return scalestudy::CopyDbCommand(args);
  if (command == "accounts") return scalestudy::AccountsCommand(args);
  if (command == "--help" || command == "-h" || command == "help") {
    std::cout << kUsage;
    return 0;
  }
  std::cerr << "scalestudy: unknown command '" << command << "'\n\n" << kUsage;
  return 2;
}
