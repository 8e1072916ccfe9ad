#include "study/step_views.h"

#include "study/message_catalog.h"
#include "study/token.h"

namespace scalestudy::study {

base::StatusOr<NewStep> MakeStep(const StudyContext& study, const Session& session, int index,
                                 bool ended_early, const PosteriorSource& posterior) {
  // Ended early: the plan's last step (the end), at this index.
  const PlannedStep planned =
      session.plan[ended_early ? session.plan.size() - 1 : static_cast<size_t>(index)];
  const StepContext context{study, session.row, planned, posterior, ended_early};
  auto payload = StepTypeFor(planned.kind).Payload(context);
  if (!payload.ok()) return payload.status();
  std::uint8_t id[12];
  if (base::Status s = RandomBytes(id, sizeof(id)); !s.ok()) return s;
  NewStep out;
  out.row.index = index;
  out.row.public_id = ToHex(id);
  out.row.kind = planned.kind;
  if (planned.block_position.has_value()) out.row.block_position = planned.block_position.value();
  out.row.payload_json = payload->payload.dump();
  out.served = std::move(payload->served);
  return out;
}

nlohmann::json StepJson(const StudyContext& study, const Session& session, int index) {
  const store::StepRow& step = session.steps[static_cast<size_t>(index)];
  const StepType& type = StepTypeFor(step.kind);
  nlohmann::json j = nlohmann::json::parse(step.payload_json, nullptr, false);
  if (!j.is_object()) j = nlohmann::json::object();  // written by MakeStep: always an object
  j["id"] = step.public_id;
  j["kind"] = std::string(ToString(type.shown_as()));
  j["index"] = step.index;
  j["total"] = static_cast<int>(session.plan.size());
  j["withdrawal"] = study.protocol().allow_withdrawal;    // the page offers "withdraw my data"
  j["study"] = {{"title", study.protocol().title},        // for the page's title
                {"language", study.protocol().language},  // its words, <html lang> and dir
                {"dir", TextDirection(study.protocol().language)}};
  // Metadata for scripted clients and the export, not shown on the page.
  if (session.row.condition) j["study"]["condition"] = *session.row.condition;
  const bool current = index == session.current_index();
  type.Present(study.protocol(),
               current ? std::span<const StepTry>(session.tries) : std::span<const StepTry>(), j);
  return j;
}

nlohmann::json TimedOutStepJson(const StudyContext& study, const Session& session) {
  const std::string end(ToString(session.plan.back().kind));  // the plan's last step is its end
  return {{"id", "timed_out"},
          {"kind", end},
          {"index", session.current_index()},
          {"total", static_cast<int>(session.plan.size())},
          {"withdrawal", study.protocol().allow_withdrawal},
          {"study",
           {{"title", study.protocol().title},
            {"language", study.protocol().language},
            {"dir", TextDirection(study.protocol().language)}}},
          {end, {{"declined", false}, {"timed_out", true}}}};
}

}  // namespace scalestudy::study
