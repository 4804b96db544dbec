#include "task/rules_backend.h"

#include <cctype>
#include <utility>

#include "task/text.h"

namespace omni::robot {

namespace {

bool word_character(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0; }

// Whether `keyword` (lower case) occurs in `text` (lower case) as whole words: at the start or
// after a character that is no letter or digit, and at the end or before one.
bool contains_words(const std::string& text, const std::string& keyword) {
  for (std::size_t at = text.find(keyword); at != std::string::npos; at = text.find(keyword, at + 1)) {
    const std::size_t end = at + keyword.size();
    if ((at == 0 || !word_character(text[at - 1])) && (end == text.size() || !word_character(text[end]))) return true;
  }
  return false;
}

}  // namespace

RulesBackend::RulesBackend(const Params& interpreter, std::vector<std::string> default_keep)
    : default_keep_(std::move(default_keep)) {
  for (const Params& entry : interpreter.list("rules")) {
    Rule rule;
    rule.key = entry.path();
    for (const std::string& keyword : entry.strings("keywords", {})) {
      const std::string word = lower_ascii(trimmed(keyword));
      if (word.empty()) entry.fail("keywords", "a keyword is empty");
      rule.keywords.push_back(word);
    }
    if (rule.keywords.empty()) entry.fail("keywords", "missing (a non-empty list of words to look for)");
    rule.keep = entry.strings("keep", {});
    if (rule.keep.empty()) entry.fail("keep", "missing (a non-empty list of prompts, e.g. [hand, apple])");
    for (const std::string& prompt : rule.keep) {
      if (trimmed(prompt).empty()) entry.fail("keep", "a prompt is empty");
    }
    rule.task = entry.string("task", "");
    entry.reject_unknown();
    rules_.push_back(std::move(rule));
  }
}

TaskAnswer RulesBackend::interpret(const TaskRequest& request) {
  TaskAnswer answer;
  const auto answer_with = [&](const std::vector<std::string>& keep) {
    answer.keep.assign(request.views.size(), keep);
    return answer;
  };
  if (request.instruction.empty()) {
    answer.rationale = "no instruction: the configured prompts (task.keep)";
    return answer_with(default_keep_);
  }
  const std::string instruction = lower_ascii(request.instruction);
  for (const Rule& rule : rules_) {
    for (const std::string& keyword : rule.keywords) {
      if (!contains_words(instruction, keyword)) continue;
      answer.task = rule.task;
      if (!rule.task.empty()) answer.task_key = rule.key + ".task";
      answer.rationale = rule.key + " matched '" + keyword + "'";
      return answer_with(rule.keep);
    }
  }
  answer.rationale = "no rule matched the instruction: the configured prompts (task.keep)";
  return answer_with(default_keep_);
}

}  // namespace omni::robot
