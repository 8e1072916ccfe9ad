// Subcommands of the `scalestudy` executable. Each returns the process exit code.
#ifndef SERVER_CLI_COMMANDS_H_
#define SERVER_CLI_COMMANDS_H_

#include <string>
#include <vector>

namespace scalestudy {

// `scalestudy simulate ...`: the paper's simulation protocol; see --help.
int SimulateCommand(const std::vector<std::string>& args);
// `scalestudy simulate --protocol FILE ...`: a study protocol played by simulated participants.
int SimulateProtocolCommand(const std::vector<std::string>& args);

// `scalestudy envs generate driver|fetch ...`: trajectory sets of the paper's environments.
int EnvsCommand(const std::vector<std::string>& args);

// `scalestudy render --set DIR`: the videos and posters of a generated set.
int RenderCommand(const std::vector<std::string>& args);

// `scalestudy migrate --db FILE`: applies the schema migrations.
int MigrateCommand(const std::vector<std::string>& args);

// `scalestudy check-protocol FILE...`: validates protocol files.
int CheckProtocolCommand(const std::vector<std::string>& args);

// `scalestudy serve --protocol FILE ...`: runs a study.
int ServeCommand(const std::vector<std::string>& args);

// `scalestudy bot --url URL ...`: simulated participants over HTTP.
int BotCommand(const std::vector<std::string>& args);

// `scalestudy export --db FILE --format csv|json --out DIR`: the data for analysis.
int ExportCommand(const std::vector<std::string>& args);

// `scalestudy analyze --db FILE --protocol FILE --out DIR`: the paper's measures and report.
int AnalyzeCommand(const std::vector<std::string>& args);
// scalestudy media check DIR | media prepare IN OUT: clips for the web (media/clip_check.h).
int MediaCommand(const std::vector<std::string>& args);

// `scalestudy backup --db FILE --out FILE`: an online copy of the database and its secret.
int BackupCommand(const std::vector<std::string>& args);

// `scalestudy copy-db --from DB --to DB [--study ID]`: a study moved to another database.
int CopyDbCommand(const std::vector<std::string>& args);

// `scalestudy accounts add|list|disable|enable|reset|grant|revoke ...`: experimenter accounts.
int AccountsCommand(const std::vector<std::string>& args);

}  // namespace scalestudy

#endif  // SERVER_CLI_COMMANDS_H_
