#!/usr/bin/python3
"""Exports the end-to-end check models to ONNX with PyTorch reference inputs and outputs.

    /usr/bin/python3 tests/e2e/export_torch_models.py OUT_DIR

For each model NAME it writes OUT_DIR/NAME.onnx, OUT_DIR/NAME.input_<input>.npy and
OUT_DIR/NAME.expected_<output>.npy. Weights are seeded random (nothing is downloaded), and
scaled so the outputs have magnitude ~1, which is what the 1e-4 tolerance refers to.
"""
import os
import sys

import numpy as np
import torch
import torchvision


class TinyDecoder(torch.nn.Module):
    """A small nn.TransformerDecoder: the layer type of the policy's ACT variant."""

    def __init__(self, d_model=64, heads=4, layers=2, queries=10, tokens=20):
        super().__init__()
        layer = torch.nn.TransformerDecoderLayer(d_model, heads, dim_feedforward=128, dropout=0.0, batch_first=True)
        self.decoder = torch.nn.TransformerDecoder(layer, layers)
        self.queries = torch.nn.Parameter(torch.randn(1, queries, d_model) * 0.5)
        self.head = torch.nn.Linear(d_model, 13)

    def forward(self, memory):
        tgt = self.queries.expand(memory.shape[0], -1, -1)
        return self.head(self.decoder(tgt, memory))


class RecurrentHead(torch.nn.Module):
    """A robomimic-style BC-RNN head: a 2-layer recurrent net over a feature sequence, then a
    linear layer on every step (GRU: PyTorch exports linear_before_reset = 1)."""

    def __init__(self, cell, features=12, hidden=16, bidirectional=False):
        super().__init__()
        self.rnn = cell(features, hidden, num_layers=2, batch_first=True, bidirectional=bidirectional)
        self.head = torch.nn.Linear(hidden * (2 if bidirectional else 1), 7)

    def forward(self, x):
        return self.head(self.rnn(x)[0])


class TrainModeBlock(torch.nn.Module):
    """Conv, BatchNorm, ReLU and Dropout(0), exported from train mode (TrainingMode.PRESERVE):
    BatchNormalization with training_mode = 1 (batch statistics, running-statistics outputs
    nobody reads) and Dropout with training_mode true and ratio 0."""

    def __init__(self):
        super().__init__()
        self.conv = torch.nn.Conv2d(3, 8, 3, padding=1)
        self.bn = torch.nn.BatchNorm2d(8)
        self.drop = torch.nn.Dropout(0.0)

    def forward(self, x):
        return self.drop(torch.relu(self.bn(self.conv(x))))


def export(name, model, inputs, out_dir, opset=17, train=False):
    model.train(train)
    with torch.no_grad():
        expected = model(*inputs.values())
    path = os.path.join(out_dir, name + ".onnx")
    torch.onnx.export(model, tuple(inputs.values()), path, input_names=list(inputs), output_names=["output"],
                      opset_version=opset, do_constant_folding=False,
                      training=torch.onnx.TrainingMode.PRESERVE if train else torch.onnx.TrainingMode.EVAL)
    for key, value in inputs.items():
        np.save(os.path.join(out_dir, f"{name}.input_{key}.npy"), value.numpy())
    np.save(os.path.join(out_dir, f"{name}.expected_output.npy"), expected.numpy())
    print(f"exported {path}: output {tuple(expected.shape)}, max |output| {expected.abs().max().item():.3f}")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out_dir = sys.argv[1]
    os.makedirs(out_dir, exist_ok=True)
    torch.manual_seed(0)
    torch.set_num_threads(2)

    resnet = torchvision.models.resnet18(weights=None)
    # Random BN statistics, so BN folding is exercised with non-trivial values.
    for m in resnet.modules():
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.uniform_(-0.1, 0.1)
            m.running_var.uniform_(0.5, 1.5)
            m.weight.data.uniform_(0.5, 1.5)
            m.bias.data.uniform_(-0.1, 0.1)
    with torch.no_grad():
        resnet.fc.weight.mul_(0.05)
    export("resnet18", resnet, {"input": torch.rand(1, 3, 224, 224) * 2 - 1}, out_dir)

    export("transformer_decoder", TinyDecoder(), {"memory": torch.randn(1, 20, 64)}, out_dir)
    export("train_mode_block", TrainModeBlock(), {"input": torch.randn(2, 3, 7, 9)}, out_dir, train=True)
    export("lstm_head", RecurrentHead(torch.nn.LSTM), {"features": torch.randn(2, 9, 12)}, out_dir)
    export("gru_head_bidirectional", RecurrentHead(torch.nn.GRU, bidirectional=True),
           {"features": torch.randn(2, 9, 12)}, out_dir)


if __name__ == "__main__":
    main()
