// What the task interpreter decided for a run (task/task_interpreter.h): which backend's answer
// is used, the prompts kept in each view, the DABN task and where it came from, the
// rationale, and whether the configured backend failed and the rules stood in (and why).
// `omni-robot run` puts it into metrics.json, eval into eval.json, record into
// task_interpretation.json; run and eval draw summary() on the first annotated frame.
#pragma once

#include <string>
#include <vector>

namespace omni::robot {

struct TaskInterpretation {
  std::string backend;             // whose answer is used: "rules" | "openai"
  std::string configured_backend;  // task.interpreter.backend
  std::string instruction;         // "" : none given
  std::vector<std::string> views;  // the model's view order
  std::vector<std::vector<std::string>> keep;  // per view: the prompts the first-frame segmentation keeps
  std::string task;                // the task the policy runs; "" : no model, or a model without tasks
  std::string task_source;         // "policy.task" | "interpreter" | "the model's first task" | ""
  std::string interpreted_task;    // the backend's own answer ("" : it named none)
  std::string rationale;
  bool fell_back = false;          // the configured backend failed; the rules answered
  std::string fallback_reason;     // why it failed

  // Every view's prompts, each once, in the order first seen (the segmenter's prompt list).
  std::vector<std::string> prompts() const;
  // One JSON object with every field above (keep as {view: [prompts]}); indent < 0: one line.
  std::string json(int indent = -1) const;
  // Two or three short lines for the start-up print and the first annotated frame.
  std::vector<std::string> summary() const;
};

}  // namespace omni::robot
