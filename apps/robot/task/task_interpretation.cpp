#include "task/task_interpretation.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "task/text.h"

namespace omni::robot {

std::vector<std::string> TaskInterpretation::prompts() const {
  std::vector<std::string> all;
  for (const std::vector<std::string>& view : keep) {
    for (const std::string& p : view) {
      if (std::find(all.begin(), all.end(), p) == all.end()) all.push_back(p);
    }
  }
  return all;
}

std::string TaskInterpretation::json(int indent) const {
  nlohmann::json per_view = nlohmann::json::object();
  for (std::size_t v = 0; v < views.size() && v < keep.size(); ++v) per_view[views[v]] = keep[v];
  const nlohmann::json j = {{"backend", backend},
                            {"configured_backend", configured_backend},
                            {"instruction", instruction},
                            {"keep", per_view},
                            {"task", task},
                            {"task_source", task_source},
                            {"interpreted_task", interpreted_task},
                            {"rationale", rationale},
                            {"fell_back", fell_back},
                            {"fallback_reason", fallback_reason}};
  return j.dump(indent);
}

std::vector<std::string> TaskInterpretation::summary() const {
  std::vector<std::string> lines;
  std::string head = "task interpreter: " + backend;
  if (fell_back) head += " (fallback: " + configured_backend + " failed: " + fallback_reason + ")";
  head += instruction.empty() ? ", no instruction" : ", \"" + single_line(instruction) + "\"";
  lines.push_back(head);
  const bool same_everywhere = std::all_of(keep.begin(), keep.end(), [&](const auto& k) { return k == keep.front(); });
  std::string prompts_line = "keep: ";
  if (same_everywhere && !keep.empty()) {
    prompts_line += joined(keep.front()) + (keep.size() > 1 ? " (every view)" : "");
  } else {
    for (std::size_t v = 0; v < views.size() && v < keep.size(); ++v) {
      prompts_line += (v ? "; " : "") + views[v] + ": " + joined(keep[v]);
    }
  }
  if (!task.empty()) {
    prompts_line += "   task: " + task + " (" + task_source + ")";
    if (!interpreted_task.empty() && interpreted_task != task) prompts_line += ", the interpreter said " + interpreted_task;
  }
  lines.push_back(prompts_line);
  if (!rationale.empty()) lines.push_back("why: " + single_line(rationale));
  return lines;
}

}  // namespace omni::robot
