#include "task/openai_backend.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "task/http_post.h"
#include "task/text.h"

namespace omni::robot {

namespace {

using nlohmann::json;

constexpr std::size_t kMaxAnswerBytes = 4 << 20;
constexpr std::size_t kMaxPrompts = 16, kMaxPromptChars = 64, kMaxRationaleChars = 500;
constexpr int kJpegQuality = 90;

constexpr const char* kSystemPrompt =
    "You interpret tasks for a robot manipulation policy that sees only what a segmentation mask keeps. "
    "Given a task instruction and the first camera image of every view, list for each view the prompts "
    "to keep visible: \"hand\" for the robot's hand, and a short lower-case noun for each object the "
    "task acts on (for example \"apple\"). Leave out everything else. Choose the policy task the "
    "instruction asks for. Answer with JSON only, following the schema; the rationale is one short sentence.";

// A piece of untrusted text fit for an error message: one line, at most `limit` characters.
std::string excerpt(const std::string& text, std::size_t limit = 120) {
  std::string out;
  for (char c : text.substr(0, limit)) out += std::isprint(static_cast<unsigned char>(c)) ? c : ' ';
  return text.size() > limit ? out + "..." : out;
}

std::string base64(const std::vector<unsigned char>& bytes) {
  static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    const unsigned v = (bytes[i] << 16) | (n > 1 ? bytes[i + 1] << 8 : 0) | (n > 2 ? bytes[i + 2] : 0);
    out += kDigits[(v >> 18) & 63];
    out += kDigits[(v >> 12) & 63];
    out += n > 1 ? kDigits[(v >> 6) & 63] : '=';
    out += n > 2 ? kDigits[v & 63] : '=';
  }
  return out;
}

std::string jpeg_data_url(const cv::Mat& bgr, const std::string& view) {
  std::vector<unsigned char> jpeg;
  check(!bgr.empty() && cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, kJpegQuality}),
        "task interpreter: cannot encode the first frame of view '" + view + "' as JPEG");
  return "data:image/jpeg;base64," + base64(jpeg);
}

json string_schema(const std::vector<std::string>& choices) {
  json schema = {{"type", "string"}};
  if (!choices.empty()) schema["enum"] = choices;
  return schema;
}

json answer_schema(const TaskRequest& request, const std::vector<std::string>& vocabulary) {
  json task = {{"type", "string"}};
  if (request.task_names) task["enum"] = request.task_names->empty() ? std::vector<std::string>{""} : *request.task_names;
  const json view = {{"type", "object"},
                     {"properties",
                      {{"name", string_schema(request.views)},
                       {"keep", {{"type", "array"}, {"items", string_schema(vocabulary)}}}}},
                     {"required", {"name", "keep"}},
                     {"additionalProperties", false}};
  return {{"type", "object"},
          {"properties", {{"views", {{"type", "array"}, {"items", view}}}, {"task", task}, {"rationale", {{"type", "string"}}}}},
          {"required", {"views", "task", "rationale"}},
          {"additionalProperties", false}};
}

std::string user_text(const TaskRequest& request, const std::vector<std::string>& vocabulary) {
  std::string text = "Instruction: " + request.instruction + "\nCamera views, in the order of the images: " +
                     joined(request.views) + ".\n";
  if (!request.task_names) {
    text += "No policy is loaded: answer task as an empty string.\n";
  } else if (request.task_names->empty()) {
    text += "The policy has no task names: answer task as an empty string.\n";
  } else {
    text += "The policy's tasks (answer one): " + joined(*request.task_names) + ".\n";
  }
  if (!vocabulary.empty()) text += "Prompts the segmenter knows (use only these): " + joined(vocabulary) + ".\n";
  return text;
}

[[noreturn]] void schema_violation(const std::string& problem) {
  throw TaskInterpreterError("the answer breaks the schema: " + problem);
}

// `object`'s keys are exactly `keys`.
void expect_keys(const json& object, const std::vector<std::string>& keys, const std::string& where) {
  if (!object.is_object()) schema_violation(where + " is not an object");
  for (const std::string& key : keys) {
    if (!object.contains(key)) schema_violation(where + " has no '" + key + "'");
  }
  for (const auto& item : object.items()) {
    if (std::find(keys.begin(), keys.end(), item.key()) == keys.end()) {
      schema_violation(where + " has the unexpected key '" + excerpt(item.key(), 40) + "'");
    }
  }
}

std::string normalized_prompt(const std::string& prompt) { return lower_ascii(trimmed(prompt)); }

// The prompts of one view's "keep", checked.
std::vector<std::string> view_prompts(const json& keep, const std::string& where, const std::vector<std::string>& vocabulary) {
  if (!keep.is_array()) schema_violation(where + ".keep is not a list");
  if (keep.empty()) schema_violation(where + ".keep is empty");
  if (keep.size() > kMaxPrompts) schema_violation(where + ".keep has more than " + std::to_string(kMaxPrompts) + " prompts");
  std::vector<std::string> prompts;
  for (const json& item : keep) {
    if (!item.is_string()) schema_violation(where + ".keep holds a " + std::string(item.type_name()) + ", not text");
    const std::string prompt = normalized_prompt(item.get<std::string>());
    if (prompt.empty()) schema_violation(where + ".keep holds an empty prompt");
    if (prompt != single_line(prompt)) schema_violation(where + ".keep holds a prompt with a control character");
    if (prompt.size() > kMaxPromptChars) {
      schema_violation(where + ".keep holds a prompt longer than " + std::to_string(kMaxPromptChars) + " characters");
    }
    if (!vocabulary.empty() && std::find(vocabulary.begin(), vocabulary.end(), prompt) == vocabulary.end()) {
      schema_violation(where + ".keep holds '" + excerpt(prompt, 40) + "', not one of the vocabulary (" + joined(vocabulary) + ")");
    }
    if (std::find(prompts.begin(), prompts.end(), prompt) == prompts.end()) prompts.push_back(prompt);
  }
  return prompts;
}

// The model's JSON (choices[0].message.content) against the schema the request sent.
TaskAnswer checked_answer(const json& content, const TaskRequest& request, const std::vector<std::string>& vocabulary) {
  expect_keys(content, {"views", "task", "rationale"}, "the answer");
  if (!content["task"].is_string()) schema_violation("task is not text");
  if (!content["rationale"].is_string()) schema_violation("rationale is not text");
  if (!content["views"].is_array()) schema_violation("views is not a list");
  TaskAnswer answer;
  answer.task = content["task"].get<std::string>();
  if (request.task_names && !request.task_names->empty() && answer.task.empty()) {
    schema_violation("task is empty (the model's tasks: " + joined(*request.task_names) + ")");
  }
  answer.rationale = content["rationale"].get<std::string>();
  if (answer.rationale.size() > kMaxRationaleChars) answer.rationale = answer.rationale.substr(0, kMaxRationaleChars) + "...";
  answer.keep.resize(request.views.size());
  std::vector<bool> seen(request.views.size(), false);
  for (std::size_t i = 0; i < content["views"].size(); ++i) {
    const json& view = content["views"][i];
    const std::string where = "views[" + std::to_string(i) + "]";
    expect_keys(view, {"name", "keep"}, where);
    if (!view["name"].is_string()) schema_violation(where + ".name is not text");
    const std::string name = view["name"].get<std::string>();
    const auto at = std::find(request.views.begin(), request.views.end(), name);
    if (at == request.views.end()) {
      schema_violation(where + ".name '" + excerpt(name, 40) + "' is not a view of the model (" + joined(request.views) + ")");
    }
    const std::size_t v = static_cast<std::size_t>(at - request.views.begin());
    if (seen[v]) schema_violation("the view '" + name + "' is given twice");
    seen[v] = true;
    answer.keep[v] = view_prompts(view["keep"], where, vocabulary);
  }
  for (std::size_t v = 0; v < request.views.size(); ++v) {
    if (!seen[v]) schema_violation("no entry for the view '" + request.views[v] + "'");
  }
  return answer;
}

// The HTTP body of a chat completion -> the checked answer.
TaskAnswer parse_completion(const std::string& body, const TaskRequest& request, const std::vector<std::string>& vocabulary) {
  const json reply = json::parse(body, nullptr, false);
  if (reply.is_discarded()) throw TaskInterpreterError("the answer is not JSON: '" + excerpt(body) + "'");
  if (!reply.is_object() || !reply.contains("choices") || !reply["choices"].is_array() || reply["choices"].empty() ||
      !reply["choices"][0].is_object() || !reply["choices"][0].contains("message") ||
      !reply["choices"][0]["message"].is_object()) {
    throw TaskInterpreterError("the answer has no choices[0].message: '" + excerpt(body) + "'");
  }
  const json& choice = reply["choices"][0];
  const json& message = choice["message"];
  if (message.contains("refusal") && message["refusal"].is_string() && !message["refusal"].get<std::string>().empty()) {
    throw TaskInterpreterError("the model refused: '" + excerpt(message["refusal"].get<std::string>(), 300) + "'");
  }
  if (choice.contains("finish_reason") && choice["finish_reason"] == "length") {
    throw TaskInterpreterError("the answer was cut off (finish_reason: length)");
  }
  if (!message.contains("content") || !message["content"].is_string()) {
    throw TaskInterpreterError("choices[0].message.content is not text");
  }
  const std::string text = message["content"].get<std::string>();
  const json content = json::parse(text, nullptr, false);
  if (content.is_discarded()) throw TaskInterpreterError("choices[0].message.content is not JSON: '" + excerpt(text) + "'");
  return checked_answer(content, request, vocabulary);
}

// An HTTP error's own message (OpenAI: {"error": {"message": ...}}), else the body's start.
std::string error_message(const std::string& body) {
  const json reply = json::parse(body, nullptr, false);
  if (reply.is_object() && reply.contains("error")) {
    const json& error = reply["error"];
    if (error.is_object() && error.contains("message") && error["message"].is_string()) {
      return excerpt(error["message"].get<std::string>(), 300);
    }
    if (error.is_string()) return excerpt(error.get<std::string>(), 300);
  }
  return excerpt(body);
}

}  // namespace

OpenAiBackend::OpenAiBackend(const Params& openai) {
  std::string base = openai.string("base_url");
  if (!base.starts_with("http://") && !base.starts_with("https://")) {
    openai.fail("base_url", "'" + base + "' is not an http:// or https:// address");
  }
  while (base.ends_with("/")) base.pop_back();
  url_ = base + "/chat/completions";
  model_ = openai.string("model");
  if (model_.empty()) openai.fail("model", "is empty (the endpoint's model name, e.g. gpt-4o-mini)");
  const std::string key_variable = openai.string("api_key_env", "OPENAI_API_KEY");
  if (!key_variable.empty()) {
    const char* key = std::getenv(key_variable.c_str());
    if (key == nullptr || *key == '\0') {
      openai.fail("api_key_env", "the environment variable " + key_variable +
                                     " is not set (set it to the endpoint's API key, or api_key_env: \"\" for none)");
    }
    api_key_ = key;
  }
  timeout_s_ = openai.number("timeout_s", 30);
  if (!(timeout_s_ > 0 && timeout_s_ <= 600)) openai.fail("timeout_s", "must be in (0, 600] seconds");
  for (const std::string& word : openai.strings("vocabulary", {})) {
    const std::string prompt = normalized_prompt(word);
    if (prompt.empty()) openai.fail("vocabulary", "a prompt is empty");
    vocabulary_.push_back(prompt);
  }
  openai.reject_unknown();
}

TaskAnswer OpenAiBackend::interpret(const TaskRequest& request) {
  check(request.frames.size() == request.views.size(), "task interpreter: the openai backend needs the first frame of every view");
  json user = json::array({{{"type", "text"}, {"text", user_text(request, vocabulary_)}}});
  for (std::size_t v = 0; v < request.views.size(); ++v) {
    user.push_back({{"type", "image_url"}, {"image_url", {{"url", jpeg_data_url(request.frames[v], request.views[v])}}}});
  }
  const json body = {
      {"model", model_},
      {"messages", json::array({{{"role", "system"}, {"content", kSystemPrompt}}, {{"role", "user"}, {"content", user}}})},
      {"response_format",
       {{"type", "json_schema"},
        {"json_schema", {{"name", "task_interpretation"}, {"schema", answer_schema(request, vocabulary_)}, {"strict", true}}}}}};
  std::vector<std::string> headers = {"Content-Type: application/json", "Accept: application/json", "Expect:"};
  if (!api_key_.empty()) headers.push_back("Authorization: Bearer " + api_key_);
  const HttpResult result = http_post(url_, headers, body.dump(), timeout_s_, kMaxAnswerBytes);
  if (!result.error.empty()) throw TaskInterpreterError(result.error + " (POST " + url_ + ")");
  if (result.status < 200 || result.status > 299) {
    throw TaskInterpreterError("HTTP " + std::to_string(result.status) + " from " + url_ + ": " + error_message(result.body));
  }
  return parse_completion(result.body, request, vocabulary_);
}

}  // namespace omni::robot
