// The "openai" task interpreter backend: a vision-language model behind any OpenAI-compatible
// chat-completions endpoint that takes images (OpenAI, vLLM, llama.cpp's server, Ollama, ...).
//
//   task:
//     instruction: pick up the red apple    # required with this backend (or --instruction)
//     interpreter:
//       backend: openai
//       openai:
//         base_url: https://api.openai.com/v1   # the request goes to {base_url}/chat/completions
//         model: gpt-4o-mini
//         api_key_env: OPENAI_API_KEY   # the environment variable with the key ("": send no key)
//         timeout_s: 30                 # the whole request, connecting included
//         vocabulary: [hand, apple]     # optional: the only prompts the answer may use (those the
//                                       #   masking.segmenter knows); absent: any words
//
// One POST: a system prompt and a user message with the instruction, the view names and the
// model's task names as text and one image_url part per view (the first frame as
// data:image/jpeg;base64), and response_format json_schema (strict) asking for
// {"views": [{"name", "keep": [...]}], "task", "rationale"}. The answer is checked against
// that schema here: choices[0].message.content parsed as JSON, a refusal reported, every key
// and type, each model view exactly once, non-empty prompts (trimmed, lower case, duplicates
// dropped), the vocabulary. The key is sent as "Authorization: Bearer ..." and never printed.
#pragma once

#include <string>
#include <vector>

#include "core/params.h"
#include "task/task_backend.h"

namespace omni::robot {

class OpenAiBackend final : public TaskBackend {
 public:
  // openai: the task.interpreter.openai section. Throws ConfigError for a bad section or a
  // key variable that is not set.
  explicit OpenAiBackend(const Params& openai);

  std::string_view name() const override { return "openai"; }
  bool needs_frames() const override { return true; }
  TaskAnswer interpret(const TaskRequest& request) override;

 private:
  std::string url_;  // {base_url}/chat/completions
  std::string model_;
  std::string api_key_;  // "" : none sent
  double timeout_s_ = 30;
  std::vector<std::string> vocabulary_;
};

}  // namespace omni::robot
