// Which ONNX versions of each op the converter takes, and how an older version is rewritten
// into the opset-17 form of our IR.
//
// A node's version is the newest version of its op not above the model's opset import (ONNX's
// schema registry answers that). An older version than opset 17's is taken only if the op's
// rule says so: from `oldest_version` on, the versions differ from the latest only in ways
// that `upgrade` rewrites (or in nothing that matters to us, e.g. added dtypes). `upgrade`
// sees every node of its op, of any version: it also lowers forms of the latest one that our
// IR computes with other ops (BatchNormalization in training mode). Ops without a rule are
// taken in their latest version only.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "graph_builder.h"
#include "omni/graph/graph.h"

namespace omni::onnx_import {

// Rewrites `node` (of ONNX version `version`) into the nodes to add, in order.
using UpgradeFn = std::vector<graph::Node> (*)(graph::Node node, int version, GraphBuilder& builder);

struct OpRule {
  std::string_view op;
  int oldest_version = 1;
  UpgradeFn upgrade = nullptr;  // null: the older versions need no rewriting
};

// The rule of a default-domain op, or nullptr.
const OpRule* find_op_rule(std::string_view op);

// An op of another producer's domain that is one op of our IR, taken as it is (same inputs,
// outputs and attributes) when the model imports that domain at `domain_version`.
struct CustomOpRule {
  std::string_view domain;
  int64_t domain_version = 1;
  std::string_view op;     // its ONNX op type
  std::string_view ir_op;  // our op (graph/ops/)
};

// The rule of a custom-domain op, or nullptr.
const CustomOpRule* find_custom_op_rule(std::string_view domain, std::string_view op);

// Which version of `op` a model importing default-domain `opset` uses; 0 if ONNX has no
// such op at that opset.
int onnx_op_version(const std::string& op, int64_t opset);

}  // namespace omni::onnx_import
