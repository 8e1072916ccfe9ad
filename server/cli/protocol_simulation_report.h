// What `scalestudy simulate --protocol` writes: simulation.json and report.html from a
// ProtocolSimulationResult (protocol_simulation.h).
#ifndef SERVER_CLI_PROTOCOL_SIMULATION_REPORT_H_
#define SERVER_CLI_PROTOCOL_SIMULATION_REPORT_H_

#include <nlohmann/json.hpp>
#include <string>

#include "cli/protocol_simulation.h"
#include "study/protocol.h"

namespace scalestudy {

// The results: per size its conditions and tests (p-values, power, Hedges' g), and per test of
// the planned size the smallest N with 80 % power (null: not reached among the sizes run).
nlohmann::json ProtocolSimulationJson(const ProtocolSimulationResult& result);

// A page for the experimenter: how the simulation was run; the predicted validation
// log-likelihood per condition at the planned size as a bar chart (mean over replications, with
// the standard error a study of that size would show, as the paper's figure 5); every test's
// power at each size run, ascending, and the smallest N reaching 80 %; then each size's
// conditions and tests.
std::string ProtocolSimulationReportHtml(const study::Protocol& protocol,
                                         const ProtocolSimulationSpec& spec,
                                         const ProtocolSimulationResult& result);

// The table printed on stdout: per size the conditions and tests, then (with search sizes) the
// smallest N with 80 % power per test.
std::string ProtocolSimulationSummary(const ProtocolSimulationResult& result);

}  // namespace scalestudy

#endif  // SERVER_CLI_PROTOCOL_SIMULATION_REPORT_H_
