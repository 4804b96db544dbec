// The task interpreter (apps/robot/task/): the rules backend (keywords in any case as whole
// words, the first match, the configured keep without an instruction or a match, the task
// checked against the model), the openai backend against a fake chat-completions endpoint on
// loopback (the request it sends; a good answer; garbage, content that is not JSON, schema
// violations, a refusal, an unknown task, an HTTP error and a timeout, each with fallback
// none: a clear error, and fallback rules: the rules' answer with the reason recorded), the
// config checks, and omni-robot run / eval / record using it.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdlib>
#include <functional>
#include <nlohmann/json.hpp>

#include "fakes/fake_chat_endpoint.h"
#include "loop_fixture.h"
#include "task/task_interpreter.h"

namespace omni::robot {
namespace {

namespace fs = std::filesystem;
using Prompts = std::vector<std::vector<std::string>>;

const std::vector<std::string> kViews = {"cam_high", "cam_wrist"};
const std::vector<std::string> kTasks = {"task_a", "task_b"};
constexpr const char* kKeyVariable = "OMNI_TEST_TASK_INTERPRETER_KEY";
constexpr const char* kKey = "sk-test-do-not-print";

Params task_section(const std::string& yaml) { return Params(YAML::Load(yaml), "task"); }

Prompts everywhere(const std::vector<std::string>& keep) { return Prompts(kViews.size(), keep); }

TaskInterpretation interpret_rules(const std::string& yaml, const std::string& fixed_task = "") {
  TaskInterpreter interpreter(task_section(yaml));
  EXPECT_FALSE(interpreter.needs_frames());
  return interpreter.interpret(kViews, kTasks, {}, fixed_task);
}

// The message of the exception E that `f` throws ("" and a failure when it throws none).
template <typename E>
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "no exception";
  return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// ---------------------------------------------------------------------------------------------
// rules

TEST(TaskInterpreterRules, ANameAndKeepWithoutInstructionGiveTheConfiguredPrompts) {
  // The config every existing setup has: task {name, keep}, nothing else.
  const TaskInterpretation t = interpret_rules("{name: pick up the apple, keep: [hand, apple]}");
  EXPECT_EQ(t.backend, "rules");
  EXPECT_EQ(t.configured_backend, "rules");
  EXPECT_FALSE(t.fell_back);
  EXPECT_EQ(t.keep, everywhere({"hand", "apple"}));
  EXPECT_EQ(t.prompts(), (std::vector<std::string>{"hand", "apple"}));
  EXPECT_EQ(t.task, "task_a");  // as the policy picks without policy.task: the model's first
  EXPECT_EQ(t.task_source, "the model's first task");
  EXPECT_EQ(t.interpreted_task, "");
  EXPECT_TRUE(contains(t.rationale, "no instruction")) << t.rationale;

  TaskInterpreter named(task_section("{name: pick up the apple, keep: [hand, apple]}"));
  EXPECT_EQ(named.name(), "pick up the apple");
  // policy.task given: it is the task.
  const TaskInterpretation fixed = interpret_rules("{keep: [hand, apple]}", "task_b");
  EXPECT_EQ(fixed.task, "task_b");
  EXPECT_EQ(fixed.task_source, "policy.task");
  // No keep: the hand alone (as before).
  EXPECT_EQ(interpret_rules("{}").keep, everywhere({"hand"}));
  // A rules table does not matter without an instruction.
  EXPECT_EQ(interpret_rules("{keep: [hand, apple], interpreter: {rules: [{keywords: [apple], keep: [hand, red], task: "
                            "task_b}]}}")
                .keep,
            everywhere({"hand", "apple"}));
}

constexpr const char* kRules = R"(rules: [{keywords: [red cup, mug], keep: [hand, cup], task: task_b},
                                         {keywords: [apple], keep: [hand, apple]},
                                         {keywords: [cup, Apple], keep: [hand, bowl], task: task_a}])";

std::string with_instruction(const std::string& instruction) {
  return "{keep: [hand], instruction: '" + instruction + "', interpreter: {" + kRules + "}}";
}

TEST(TaskInterpreterRules, KeywordsMatchWholeWordsInAnyCase) {
  for (const char* instruction : {"Pick up the APPLE.", "apple", "grab the apple, then lift", "(Apple)"}) {
    const TaskInterpretation t = interpret_rules(with_instruction(instruction));
    EXPECT_EQ(t.keep, everywhere({"hand", "apple"})) << instruction;
    EXPECT_TRUE(contains(t.rationale, "task.interpreter.rules[1] matched 'apple'")) << t.rationale;
    EXPECT_EQ(t.instruction, instruction);
  }
  // A phrase matches as a phrase, in any case: with two spaces "red cup" (rule 0) does not
  // match, and rule 2's "cup" does.
  EXPECT_EQ(interpret_rules(with_instruction("lift the Red Cup")).keep, everywhere({"hand", "cup"}));
  EXPECT_EQ(interpret_rules(with_instruction("lift the RED  cup")).keep, everywhere({"hand", "bowl"}));
  // Parts of words do not match.
  for (const char* instruction : {"pick the pineapple", "apples and pears", "open the cupboard", "mugs"}) {
    const TaskInterpretation t = interpret_rules(with_instruction(instruction));
    EXPECT_EQ(t.keep, everywhere({"hand"})) << instruction;
    EXPECT_TRUE(contains(t.rationale, "no rule matched")) << t.rationale;
    EXPECT_EQ(t.interpreted_task, "");
  }
}

TEST(TaskInterpreterRules, TheFirstMatchingRuleWins) {
  // "mug" (rule 0) and "apple" (rules 1 and 2) both occur: rule 0 is first.
  TaskInterpretation t = interpret_rules(with_instruction("put the apple in the mug"));
  EXPECT_EQ(t.keep, everywhere({"hand", "cup"}));
  EXPECT_EQ(t.interpreted_task, "task_b");
  EXPECT_EQ(t.task, "task_b");
  EXPECT_EQ(t.task_source, "interpreter");
  // "apple" matches rules 1 and 2: rule 1, which names no task: the model's first.
  t = interpret_rules(with_instruction("Apple"));
  EXPECT_EQ(t.keep, everywhere({"hand", "apple"}));
  EXPECT_EQ(t.interpreted_task, "");
  EXPECT_EQ(t.task, "task_a");
  // Only rule 2 has "cup".
  t = interpret_rules(with_instruction("a cup"));
  EXPECT_EQ(t.keep, everywhere({"hand", "bowl"}));
  EXPECT_EQ(t.task, "task_a");
  EXPECT_EQ(t.task_source, "interpreter");
}

TEST(TaskInterpreterRules, PolicyTaskWinsOverTheRulesTask) {
  const TaskInterpretation t = interpret_rules(with_instruction("the mug"), "task_a");
  EXPECT_EQ(t.task, "task_a");
  EXPECT_EQ(t.task_source, "policy.task");
  EXPECT_EQ(t.interpreted_task, "task_b");
  EXPECT_TRUE(contains(t.summary()[1], "the interpreter said task_b")) << t.summary()[1];
}

TEST(TaskInterpreterRules, ARuleTaskTheModelDoesNotHaveIsAConfigError) {
  const std::string yaml = "{instruction: stack the blocks, interpreter: {rules: [{keywords: [apple], keep: [hand], task: "
                           "nope}, {keywords: [blocks], keep: [hand, block], task: juggle}]}}";
  const std::string message = error_of<ConfigError>([&] { interpret_rules(yaml); });
  EXPECT_TRUE(contains(message, "task.interpreter.rules[1].task: the model has no task 'juggle' (its tasks: task_a, task_b)"))
      << message;
  // Rule 0 ('nope') does not match: only the rule used is checked.
  EXPECT_FALSE(contains(message, "nope")) << message;
  // A model without tasks has none of them either.
  TaskInterpreter no_tasks(task_section(yaml));
  EXPECT_THROW(no_tasks.interpret(kViews, std::vector<std::string>{}, {}, ""), ConfigError);
  // Without a model (record) the task is recorded, not checked.
  TaskInterpreter no_model(task_section(yaml));
  const TaskInterpretation t = no_model.interpret(kViews, std::nullopt, {}, "");
  EXPECT_EQ(t.task, "juggle");
  EXPECT_EQ(t.keep, everywhere({"hand", "block"}));
}

TEST(TaskInterpreterRules, BadSectionsAreConfigErrorsNamingTheKey) {
  const auto config_error = [](const std::string& yaml) {
    return error_of<ConfigError>([&] { TaskInterpreter interpreter(task_section(yaml)); });
  };
  EXPECT_TRUE(contains(config_error("{keep: [hand], instrucion: pick}"), "unknown config key(s): task.instrucion"));
  EXPECT_TRUE(contains(config_error("{interpreter: {backend: gpt}}"),
                       "task.interpreter.backend: 'gpt' is not one of: rules, openai"));
  EXPECT_TRUE(contains(config_error("{interpreter: {fallback: openai}}"),
                       "task.interpreter.fallback: 'openai' is not one of: none, rules"));
  EXPECT_TRUE(contains(config_error("{interpreter: {rules: [{keep: [hand]}]}}"), "task.interpreter.rules[0].keywords: missing"));
  EXPECT_TRUE(contains(config_error("{interpreter: {rules: [{keywords: [a], keep: []}]}}"), "task.interpreter.rules[0].keep: missing"));
  EXPECT_TRUE(contains(config_error("{interpreter: {rules: [{keywords: [' '], keep: [hand]}]}}"),
                       "task.interpreter.rules[0].keywords: a keyword is empty"));
  EXPECT_TRUE(contains(config_error("{interpreter: {rules: [{keywords: [a], keep: [hand], when: x}]}}"),
                       "unknown config key(s): task.interpreter.rules[0].when"));
  EXPECT_TRUE(contains(config_error("{interpreter: {rules: {keywords: [a]}}}"), "task.interpreter.rules: expected a list"));
  EXPECT_TRUE(contains(config_error("{interpreter: {extra: 1}}"), "unknown config key(s): task.interpreter.extra"));
}

// ---------------------------------------------------------------------------------------------
// openai, against the fake endpoint

std::vector<unsigned char> base64_decode(const std::string& text) {
  static const std::string digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<unsigned char> out;
  unsigned value = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=') break;
    const std::size_t d = digits.find(c);
    if (d == std::string::npos) return {};
    value = (value << 6) | static_cast<unsigned>(d);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>((value >> bits) & 0xff));
    }
  }
  return out;
}

// The model's JSON for the two views.
std::string content(const std::string& high_keep, const std::string& wrist_keep, const std::string& task) {
  return R"({"views": [{"name": "cam_wrist", "keep": )" + wrist_keep + R"(}, {"name": "cam_high", "keep": )" + high_keep +
         R"(}], "task": )" + task + R"(, "rationale": "The apple lies on the table in front of the hand."})";
}

const std::string kGoodAnswer = content(R"(["hand", "Apple ", "hand"])", R"(["hand"])", R"("task_b")");

class OpenAiBackend : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv(kKeyVariable, kKey, 1);
    ::setenv("NO_PROXY", "127.0.0.1", 1);  // the fake is on loopback, whatever proxy the machine has
  }

  // The task section: the openai backend on the fake, and one rule for the fallback.
  std::string config(const std::string& fallback, const std::string& openai_extra = "",
                     const std::string& timeout_s = "10") const {
    return "{keep: [hand], instruction: pick up the apple, interpreter: {backend: openai, fallback: " + fallback +
           ", rules: [{keywords: [apple], keep: [hand, apple], task: task_a}], openai: {base_url: '" + endpoint.base_url() +
           "', model: fake-vlm, api_key_env: " + kKeyVariable + ", timeout_s: " + timeout_s + openai_extra + "}}}";
  }

  static std::vector<cv::Mat> frames() {
    return {cv::Mat(64, 80, CV_8UC3, cv::Scalar(200, 40, 40)), cv::Mat(64, 80, CV_8UC3, cv::Scalar(40, 200, 40))};
  }

  TaskInterpretation interpret(const std::string& yaml,
                               const std::optional<std::vector<std::string>>& task_names = kTasks) const {
    TaskInterpreter interpreter(task_section(yaml));
    EXPECT_TRUE(interpreter.needs_frames());
    return interpreter.interpret(kViews, task_names, frames(), "");
  }

  fakes::FakeChatEndpoint endpoint;
};

TEST_F(OpenAiBackend, AGoodAnswerGivesPromptsPerViewAndTheTask) {
  endpoint.answer(kGoodAnswer);
  const TaskInterpretation t = interpret(config("none"));
  EXPECT_EQ(t.backend, "openai");
  EXPECT_FALSE(t.fell_back);
  ASSERT_EQ(t.keep.size(), 2u);
  EXPECT_EQ(t.keep[0], (std::vector<std::string>{"hand", "apple"}));  // cam_high: trimmed, lower case, once
  EXPECT_EQ(t.keep[1], (std::vector<std::string>{"hand"}));           // cam_wrist
  EXPECT_EQ(t.task, "task_b");
  EXPECT_EQ(t.task_source, "interpreter");
  EXPECT_EQ(t.rationale, "The apple lies on the table in front of the hand.");
  EXPECT_EQ(endpoint.requests(), 1u);

  const nlohmann::json json = nlohmann::json::parse(t.json());
  EXPECT_EQ(json["keep"]["cam_high"], nlohmann::json({"hand", "apple"}));
  EXPECT_EQ(json["keep"]["cam_wrist"], nlohmann::json({"hand"}));
  EXPECT_EQ(json["backend"], "openai");
  EXPECT_EQ(json["fell_back"], false);
  EXPECT_EQ(json["instruction"], "pick up the apple");
  EXPECT_FALSE(contains(t.json(), kKey));
  for (const std::string& line : t.summary()) EXPECT_FALSE(contains(line, kKey));
}

TEST_F(OpenAiBackend, TheRequestCarriesTheInstructionTheImagesAndTheSchema) {
  endpoint.answer(kGoodAnswer);
  interpret(config("none"));
  const std::string head = endpoint.last_request_head();
  EXPECT_TRUE(head.starts_with("POST /v1/chat/completions HTTP/1.1")) << head;
  EXPECT_TRUE(contains(head, std::string("Authorization: Bearer ") + kKey)) << head;
  EXPECT_TRUE(contains(head, "Content-Type: application/json")) << head;

  const nlohmann::json body = nlohmann::json::parse(endpoint.last_request_body());
  EXPECT_EQ(body["model"], "fake-vlm");
  ASSERT_EQ(body["messages"].size(), 2u);
  EXPECT_EQ(body["messages"][0]["role"], "system");
  EXPECT_TRUE(body["messages"][0]["content"].is_string());
  EXPECT_EQ(body["messages"][1]["role"], "user");
  const nlohmann::json& parts = body["messages"][1]["content"];
  ASSERT_EQ(parts.size(), 3u);  // the text, one image per view
  EXPECT_EQ(parts[0]["type"], "text");
  const std::string text = parts[0]["text"];
  EXPECT_TRUE(contains(text, "pick up the apple")) << text;
  EXPECT_TRUE(contains(text, "cam_high, cam_wrist")) << text;
  EXPECT_TRUE(contains(text, "task_a, task_b")) << text;
  const std::vector<cv::Mat> sent = frames();
  for (std::size_t v = 0; v < 2; ++v) {
    EXPECT_EQ(parts[v + 1]["type"], "image_url");
    const std::string url = parts[v + 1]["image_url"]["url"];
    const std::string prefix = "data:image/jpeg;base64,";
    ASSERT_TRUE(url.starts_with(prefix));
    const cv::Mat image = cv::imdecode(base64_decode(url.substr(prefix.size())), cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty()) << "view " << v << " is not a JPEG";
    EXPECT_EQ(image.size(), sent[v].size());
    const cv::Scalar mean = cv::mean(image), expected = cv::mean(sent[v]);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean[c], expected[c], 8) << "view " << v << " channel " << c;
  }
  const nlohmann::json& format = body["response_format"];
  EXPECT_EQ(format["type"], "json_schema");
  EXPECT_EQ(format["json_schema"]["strict"], true);
  EXPECT_FALSE(format["json_schema"]["name"].get<std::string>().empty());
  const nlohmann::json& schema = format["json_schema"]["schema"];
  EXPECT_EQ(schema["required"], nlohmann::json({"views", "task", "rationale"}));
  EXPECT_EQ(schema["additionalProperties"], false);
  EXPECT_EQ(schema["properties"]["task"]["enum"], nlohmann::json(kTasks));
  EXPECT_EQ(schema["properties"]["views"]["items"]["properties"]["name"]["enum"], nlohmann::json(kViews));
}

TEST_F(OpenAiBackend, WithoutAModelTheTaskIsRecordedNotChecked) {
  endpoint.answer(content(R"(["hand", "apple"])", R"(["hand"])", R"("")"));
  const TaskInterpretation t = interpret(config("none"), std::nullopt);
  EXPECT_EQ(t.task, "");
  EXPECT_EQ(t.task_source, "");
  const nlohmann::json schema =
      nlohmann::json::parse(endpoint.last_request_body())["response_format"]["json_schema"]["schema"];
  EXPECT_FALSE(schema["properties"]["task"].contains("enum"));
}

TEST_F(OpenAiBackend, NoKeyVariableSendsNoAuthorization) {
  endpoint.answer(kGoodAnswer);
  std::string yaml = config("none");
  yaml.replace(yaml.find(kKeyVariable), std::string(kKeyVariable).size(), "''");
  interpret(yaml);
  EXPECT_FALSE(contains(endpoint.last_request_head(), "Authorization")) << endpoint.last_request_head();
}

TEST_F(OpenAiBackend, TheVocabularyLimitsThePrompts) {
  endpoint.answer(kGoodAnswer);
  EXPECT_EQ(interpret(config("none", ", vocabulary: [Hand, apple]")).keep[0], (std::vector<std::string>{"hand", "apple"}));
  const nlohmann::json schema =
      nlohmann::json::parse(endpoint.last_request_body())["response_format"]["json_schema"]["schema"];
  EXPECT_EQ(schema["properties"]["views"]["items"]["properties"]["keep"]["items"]["enum"], nlohmann::json({"hand", "apple"}));
  const std::string message = error_of<TaskInterpreterError>([&] { interpret(config("none", ", vocabulary: [hand, red]")); });
  EXPECT_TRUE(contains(message, "views[1].keep holds 'apple', not one of the vocabulary (hand, red)")) << message;
}

TEST_F(OpenAiBackend, SchemaViolationsAreNamed) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {content(R"(["hand"])", R"(["hand"])", R"("task_a")").insert(1, R"("confidence": 0.9, )"),
       "the answer has the unexpected key 'confidence'"},
      {R"({"views": [{"name": "cam_high", "keep": ["hand"]}], "task": "task_a", "rationale": ""})",
       "no entry for the view 'cam_wrist'"},
      {content(R"(["hand"])", R"([])", R"("task_a")"), "views[0].keep is empty"},
      {content(R"(["hand", " "])", R"(["hand"])", R"("task_a")"), "views[1].keep holds an empty prompt"},
      {content(R"(["hand", 3])", R"(["hand"])", R"("task_a")"), "views[1].keep holds a number, not text"},
      {content(R"(["hand"])", R"(["hand"])", "7"), "task is not text"},
      {content(R"(["hand"])", R"(["hand"])", R"("")"), "task is empty (the model's tasks: task_a, task_b)"},
      {R"({"task": "task_a", "rationale": ""})", "the answer has no 'views'"},
      {R"({"views": {}, "task": "task_a", "rationale": ""})", "views is not a list"},
      {R"([1, 2])", "the answer is not an object"},
      {R"({"views": [{"name": "cam_high", "keep": ["hand"]}, {"name": "cam_chest", "keep": ["hand"]}], "task": "task_a",
          "rationale": ""})",
       "views[1].name 'cam_chest' is not a view of the model (cam_high, cam_wrist)"},
      {R"({"views": [{"name": "cam_high", "keep": ["hand"]}, {"name": "cam_high", "keep": ["hand"]}], "task": "task_a",
          "rationale": ""})",
       "the view 'cam_high' is given twice"},
      {R"({"views": [{"name": "cam_high"}, {"name": "cam_wrist", "keep": ["hand"]}], "task": "task_a", "rationale": ""})",
       "views[0] has no 'keep'"},
  };
  for (const auto& [answer, problem] : cases) {
    endpoint.answer(answer);
    const std::string message = error_of<TaskInterpreterError>([&] { interpret(config("none")); });
    EXPECT_TRUE(contains(message, "task interpreter (openai): the answer breaks the schema: " + problem)) << message;
  }
}

TEST_F(OpenAiBackend, BadSectionsAreConfigErrorsNamingTheKey) {
  const auto config_error = [](const std::string& yaml) {
    return error_of<ConfigError>([&] { TaskInterpreter interpreter(task_section(yaml)); });
  };
  std::string yaml = config("none");
  yaml.replace(yaml.find("instruction: pick up the apple, "), 32, "");
  EXPECT_TRUE(contains(config_error(yaml), "task.instruction: missing: the openai backend interprets an instruction"))
      << config_error(yaml);
  yaml = config("none");
  yaml.replace(yaml.find(kKeyVariable), std::string(kKeyVariable).size(), "OMNI_TEST_UNSET_VARIABLE");
  ::unsetenv("OMNI_TEST_UNSET_VARIABLE");
  EXPECT_TRUE(contains(config_error(yaml),
                       "task.interpreter.openai.api_key_env: the environment variable OMNI_TEST_UNSET_VARIABLE is not set"))
      << config_error(yaml);
  EXPECT_TRUE(contains(config_error(config("none", ", temperature: 0")),
                       "unknown config key(s): task.interpreter.openai.temperature"));
  EXPECT_TRUE(contains(config_error(config("none", "", "0")), "task.interpreter.openai.timeout_s: must be in (0, 600]"));
  EXPECT_TRUE(contains(config_error("{instruction: x, interpreter: {backend: openai, openai: {model: m}}}"),
                       "task.interpreter.openai.base_url: missing"));
  EXPECT_TRUE(contains(config_error("{instruction: x, interpreter: {backend: openai, openai: {base_url: 'ftp://x', model: m}}}"),
                       "task.interpreter.openai.base_url: 'ftp://x' is not an http:// or https:// address"));
  EXPECT_EQ(endpoint.requests(), 0u);
}

// One way the endpoint fails, and what the interpreter's message says about it.
struct Fault {
  std::string name;
  std::function<void(fakes::FakeChatEndpoint&)> arm;
  std::string problem;  // part of the message
  std::string timeout_s = "10";
};

void PrintTo(const Fault& fault, std::ostream* out) { *out << fault.name; }

class OpenAiFault : public OpenAiBackend, public ::testing::WithParamInterface<Fault> {};

TEST_P(OpenAiFault, WithoutFallbackIsAClearError) {
  GetParam().arm(endpoint);
  const std::string message =
      error_of<TaskInterpreterError>([&] { interpret(config("none", "", GetParam().timeout_s)); });
  EXPECT_TRUE(message.starts_with("task interpreter (openai): ")) << message;
  EXPECT_TRUE(contains(message, GetParam().problem)) << message;
  EXPECT_TRUE(contains(message, "(task.interpreter.fallback: none)")) << message;
  EXPECT_FALSE(contains(message, kKey)) << message;
  if (GetParam().name != "Timeout") {  // a stalled request may still be unread
    EXPECT_EQ(endpoint.requests(), 1u);
  }
}

TEST_P(OpenAiFault, WithRulesFallbackUsesTheRulesAndSaysWhy) {
  GetParam().arm(endpoint);
  const TaskInterpretation t = interpret(config("rules", "", GetParam().timeout_s));
  EXPECT_EQ(t.backend, "rules");
  EXPECT_EQ(t.configured_backend, "openai");
  EXPECT_TRUE(t.fell_back);
  EXPECT_TRUE(contains(t.fallback_reason, GetParam().problem)) << t.fallback_reason;
  EXPECT_EQ(t.keep, everywhere({"hand", "apple"}));  // the rule for "apple"
  EXPECT_EQ(t.task, "task_a");                       // ... and its task
  EXPECT_TRUE(contains(t.rationale, "task.interpreter.rules[0] matched 'apple'")) << t.rationale;
  const nlohmann::json json = nlohmann::json::parse(t.json());
  EXPECT_EQ(json["fell_back"], true);
  EXPECT_TRUE(contains(json["fallback_reason"], GetParam().problem));
  EXPECT_TRUE(contains(t.summary()[0], "fallback: openai failed")) << t.summary()[0];
}

INSTANTIATE_TEST_SUITE_P(
    Endpoint, OpenAiFault,
    ::testing::Values(
        Fault{"Garbage", [](fakes::FakeChatEndpoint& e) { e.garbage(); },
              "the answer is not JSON: '<html><body>502 Bad Gateway</body></html>'"},
        Fault{"ContentNotJson",
              [](fakes::FakeChatEndpoint& e) { e.answer("Sure! Keep the hand and the apple."); },
              "choices[0].message.content is not JSON: 'Sure! Keep the hand and the apple.'"},
        Fault{"SchemaViolation",
              [](fakes::FakeChatEndpoint& e) {
                e.answer(R"({"views": [{"name": "cam_high", "keep": ["hand"]}], "task": "task_a", "rationale": ""})");
              },
              "the answer breaks the schema: no entry for the view 'cam_wrist'"},
        Fault{"Refusal", [](fakes::FakeChatEndpoint& e) { e.refuse("I can't help with that."); },
              "the model refused: 'I can't help with that.'"},
        Fault{"UnknownTask",
              [](fakes::FakeChatEndpoint& e) { e.answer(content(R"(["hand", "apple"])", R"(["hand"])", R"("juggle")")); },
              "the answer names a task the model does not have: the model has no task 'juggle' (its tasks: task_a, task_b)"},
        Fault{"HttpError",
              [](fakes::FakeChatEndpoint& e) { e.http_error(500, "The server had an error while processing your request."); },
              "/v1/chat/completions: The server had an error while processing your request."},
        Fault{"Timeout", [](fakes::FakeChatEndpoint& e) { e.stall(); }, "no answer within 0.3 s (POST http://127.0.0.1:",
              "0.3"}),
    [](const ::testing::TestParamInfo<Fault>& info) { return info.param.name; });

TEST_F(OpenAiBackend, AnHttpErrorNamesItsStatus) {
  endpoint.http_error(503, "overloaded");
  const std::string message = error_of<TaskInterpreterError>([&] { interpret(config("none")); });
  EXPECT_TRUE(contains(message, "HTTP 503 from " + endpoint.base_url() + "/chat/completions: overloaded")) << message;
}

// ---------------------------------------------------------------------------------------------
// the modes

// The task section of a run on the fake (the config's rules for the fallback).
std::string task_override(const std::string& base_url, const std::string& fallback) {
  return "task={keep: [hand, apple], instruction: pick up the apple, interpreter: {backend: openai, fallback: " + fallback +
         ", rules: [{keywords: [apple], keep: [hand, apple], task: task_a}], openai: {base_url: '" + base_url +
         "', model: fake-vlm, api_key_env: " + kKeyVariable + ", timeout_s: 10}}}";
}

nlohmann::json interpretation_in(const fs::path& json_file) {
  const nlohmann::json json = nlohmann::json::parse(testing::read_file(json_file));
  EXPECT_TRUE(json.contains("task_interpretation")) << json_file;
  return json["task_interpretation"];
}

TEST_F(OpenAiBackend, RunUsesTheAnswerAndWritesItIntoMetrics) {
  const std::string model = testing::tiny_policy_model();
  ASSERT_FALSE(model.empty());
  endpoint.answer(kGoodAnswer);
  const fs::path dir = testing::scratch_dir("task_run");
  // No policy.task: the interpreter's task is the one the policy runs.
  ASSERT_EQ(testing::run_loop(testing::loop_config(model), {"policy.task=", task_override(endpoint.base_url(), "none")},
                              dir, 0.5),
            0);
  EXPECT_EQ(endpoint.requests(), 1u);
  const nlohmann::json t = interpretation_in(dir / "metrics.json");
  EXPECT_EQ(t["backend"], "openai");
  EXPECT_EQ(t["task"], "task_b");
  EXPECT_EQ(t["task_source"], "interpreter");
  EXPECT_EQ(t["keep"]["cam_high"], nlohmann::json({"hand", "apple"}));
  EXPECT_EQ(t["keep"]["cam_wrist"], nlohmann::json({"hand"}));
  EXPECT_GT(testing::metric_counter(dir / "metrics.json", "commands_sent"), 0);
  // Both views' first frames went out.
  const nlohmann::json body = nlohmann::json::parse(endpoint.last_request_body());
  EXPECT_EQ(body["messages"][1]["content"].size(), 3u);
}

TEST_F(OpenAiBackend, RunFallsBackToTheRulesAndSaysWhy) {
  const std::string model = testing::tiny_policy_model();
  ASSERT_FALSE(model.empty());
  endpoint.http_error(503, "overloaded");
  const fs::path dir = testing::scratch_dir("task_run_fallback");
  ASSERT_EQ(testing::run_loop(testing::loop_config(model), {task_override(endpoint.base_url(), "rules")}, dir, 0.5), 0);
  const nlohmann::json t = interpretation_in(dir / "metrics.json");
  EXPECT_EQ(t["backend"], "rules");
  EXPECT_EQ(t["configured_backend"], "openai");
  EXPECT_EQ(t["fell_back"], true);
  EXPECT_TRUE(contains(t["fallback_reason"], "HTTP 503")) << t;
  EXPECT_EQ(t["task"], "task_a");
  EXPECT_EQ(t["task_source"], "policy.task");  // loop_config names it
}

TEST_F(OpenAiBackend, RunWithoutFallbackStopsBeforeTheLoop) {
  const std::string model = testing::tiny_policy_model();
  ASSERT_FALSE(model.empty());
  endpoint.garbage();
  const fs::path dir = testing::scratch_dir("task_run_error");
  const std::string message = error_of<TaskInterpreterError>([&] {
    testing::run_loop(testing::loop_config(model), {task_override(endpoint.base_url(), "none")}, dir, 0.5);
  });
  EXPECT_TRUE(contains(message, "task interpreter (openai): the answer is not JSON")) << message;
  EXPECT_FALSE(fs::exists(dir / "metrics.json"));
  EXPECT_FALSE(fs::exists(dir / "actions.npy"));
}

TEST_F(OpenAiBackend, EvalSeesTheFirstTrialAndWritesTheInterpretation) {
  const std::string model = testing::tiny_policy_model();
  ASSERT_FALSE(model.empty());
  endpoint.answer(kGoodAnswer);
  YAML::Node root = YAML::Load(testing::loop_config(model));
  root["cameras"] = YAML::Load(R"([{name: cam_high, source: synthetic, viewpoint: head, width: 80, height: 64},
                                   {name: cam_wrist, source: synthetic, viewpoint: wrist, width: 80, height: 64}])");
  root["scene"] = YAML::Load("{seed: 3, width: 80, height: 64}");
  root["eval"] = YAML::Load("{trials: 1, seed: 40, time_limit_s: 0.5, video_trials: 0}");
  apply_override(root, "policy.task=");
  apply_override(root, task_override(endpoint.base_url(), "none"));
  const fs::path dir = testing::scratch_dir("task_eval");
  AppOptions options;
  options.output_dir = dir.string();
  options.quiet = true;
  ASSERT_EQ(run_eval(Params(root, ""), options), 0);
  const nlohmann::json t = interpretation_in(dir / "eval.json");
  EXPECT_EQ(t["task"], "task_b");
  EXPECT_EQ(t["keep"]["cam_wrist"], nlohmann::json({"hand"}));
  EXPECT_EQ(endpoint.requests(), 1u);
}

TEST_F(OpenAiBackend, RecordWritesTheInterpretationNextToTheEpisodes) {
  endpoint.answer(content(R"(["hand", "apple"])", R"(["hand"])", R"("")"));
  const YAML::Node root = YAML::Load(R"(
cameras:
  - {name: cam_high, source: synthetic, viewpoint: head, width: 80, height: 64}
  - {name: cam_wrist, source: synthetic, viewpoint: wrist, width: 80, height: 64}
scene: {seed: 3}
robot:
  limbs:
    - {driver: sim_arm, name: arm, dof: 7, limits: {lower: [-3.1, -3.1, -3.1, -3.1, -3.1, -3.1, -3.1], upper: [3.1, 3.1, 3.1, 3.1, 3.1, 3.1, 3.1]}}
    - {driver: sim_hand, name: hand, dof: 6, limits: {lower: [0, 0, 0, 0, 0, 0], upper: [1, 1, 1, 1, 1, 1]}}
loop: {clock: simulated}
record: {episodes: 1, episode_s: 1.0, store: masked}
)");
  YAML::Node config = root;
  apply_override(config, task_override(endpoint.base_url(), "none"));
  const fs::path dir = testing::scratch_dir("task_record");
  AppOptions options;
  options.output_dir = dir.string();
  options.quiet = true;
  ASSERT_EQ(run_record(Params(config, ""), options), 0);
  EXPECT_TRUE(fs::exists(dir / "episode_0.hdf5"));
  const nlohmann::json t = nlohmann::json::parse(testing::read_file(dir / "task_interpretation.json"));
  EXPECT_EQ(t["backend"], "openai");
  EXPECT_EQ(t["keep"]["cam_high"], nlohmann::json({"hand", "apple"}));
  EXPECT_EQ(t["task"], "");
}

}  // namespace
}  // namespace omni::robot
