// The "rules" task interpreter backend: offline, a table from keywords to prompts and a task.
//
//   task:
//     keep: [hand, apple]          # the answer without an instruction, or when no rule matches
//     interpreter:
//       rules:                     # the first rule with a keyword in the instruction wins
//         - {keywords: [apple, fruit], keep: [hand, apple], task: pick}   # task: optional
//         - {keywords: [mug, cup], keep: [hand, mug]}
//
// A keyword matches whole words of the instruction in any case of its ASCII letters ("Apple"
// and "the apple." match "apple"; "pineapple" and "apples" do not); a keyword of several
// words matches them as one phrase. Every view keeps the same prompts.
#pragma once

#include <string>
#include <vector>

#include "core/params.h"
#include "task/task_backend.h"

namespace omni::robot {

class RulesBackend final : public TaskBackend {
 public:
  // interpreter: the task.interpreter section (reads its "rules"); default_keep: task.keep.
  // Throws ConfigError for a bad rule.
  RulesBackend(const Params& interpreter, std::vector<std::string> default_keep);

  std::string_view name() const override { return "rules"; }
  bool needs_frames() const override { return false; }
  TaskAnswer interpret(const TaskRequest& request) override;

 private:
  struct Rule {
    std::string key;                    // "task.interpreter.rules[0]", for the rationale and errors
    std::vector<std::string> keywords;  // lower case
    std::vector<std::string> keep;
    std::string task;                   // "" : none
  };
  std::vector<Rule> rules_;
  std::vector<std::string> default_keep_;
};

}  // namespace omni::robot
