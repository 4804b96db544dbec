// omni._omni: the runtime's Session for Python (pybind11). The package omni (omni/__init__.py)
// re-exports it; see runtime/python/README.md for the API and its copy rules.
//
// Copies: run(feeds) copies each given array into the session's arena (one memcpy; the arena
// is where the kernels read); input_buffer(name) is a writable NumPy view onto that arena
// slot, for zero-copy feeding (fill it, then run() without feeds). Outputs come back as new
// arrays, so they stay valid after the next run. The GIL is released while the model runs;
// a per-session mutex serializes calls from several Python threads.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <mutex>
#include <optional>
#include <string>
#include <variant>

#include "omni/omni.h"

namespace py = pybind11;

namespace {

py::dtype numpy_dtype(omni::DType t) {
  switch (t) {
    case omni::DType::kFloat32: return py::dtype::of<float>();
    case omni::DType::kFloat16: return py::dtype("float16");
    case omni::DType::kBFloat16: return py::dtype("uint16");  // NumPy has no bfloat16: the raw bits
    case omni::DType::kInt8: return py::dtype::of<std::int8_t>();
    case omni::DType::kUInt8: return py::dtype::of<std::uint8_t>();
    case omni::DType::kInt32: return py::dtype::of<std::int32_t>();
    case omni::DType::kInt64: return py::dtype::of<std::int64_t>();
    case omni::DType::kBool: return py::dtype::of<bool>();
  }
  throw omni::Error("unknown dtype");
}

std::string shape_text(const std::vector<py::ssize_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? "," : "") + std::to_string(shape[i]);
  return s + "]";
}

std::vector<py::ssize_t> shape_of(const omni::TensorView& t) { return {t.shape().begin(), t.shape().end()}; }

std::string describe(const omni::TensorView& t) {
  return std::string(omni::dtype_name(t.dtype())) + shape_text(shape_of(t));
}

py::dict metadata_dict(const omni::graph::Metadata& metadata) {
  py::dict d;
  for (const auto& [key, value] : metadata) {
    std::visit([&](const auto& v) { d[py::str(key)] = py::cast(v); }, value);
  }
  return d;
}

py::tuple info_of(const omni::TensorView& t) {
  static const py::object TensorInfo = py::module_::import("collections").attr("namedtuple")("TensorInfo", "name dtype shape");
  return TensorInfo(std::string(t.name()), numpy_dtype(t.dtype()), py::tuple(py::cast(shape_of(t))));
}

class PySession {
 public:
  PySession(const std::string& path, int threads, const std::optional<std::string>& precision, const std::string& kernels,
            std::size_t max_arena_bytes, const std::optional<std::string>& isa) {
    if (threads < 1) throw py::value_error("threads must be at least 1, got " + std::to_string(threads));
    omni::SessionOptions options;
    if (precision) {
      const std::optional<omni::kernels::Precision> parsed = omni::kernels::parse_precision(*precision);
      if (!parsed) throw py::value_error("precision must be 'fp32', 'bf16' or 'int8', got '" + *precision + "'");
      options.precision = *parsed;
    }
    options.threads = threads;
    options.max_arena_bytes = max_arena_bytes;
    if (kernels == "fastest") {
      options.kernels = omni::KernelChoice::kFastest;
    } else if (kernels == "reference") {
      options.kernels = omni::KernelChoice::kReference;
    } else {
      throw py::value_error("kernels must be 'fastest' or 'reference', got '" + kernels + "'");
    }
    if (isa) {
      const std::optional<omni::kernels::Isa> parsed = omni::kernels::parse_isa(*isa);
      if (!parsed) throw py::value_error("isa must be 'avx512', 'avx2', 'neon' or 'reference', got '" + *isa + "'");
      options.max_isa = *parsed;
    }
    py::gil_scoped_release release;  // loading prepacks weights: may take a while
    session_.emplace(omni::Session::load(path, options));
  }

  py::list infos(bool inputs) const {
    py::list list;
    const std::size_t n = inputs ? session_->num_inputs() : session_->num_outputs();
    for (std::size_t i = 0; i < n; ++i) list.append(info_of(inputs ? session_->input(i) : session_->output(i)));
    return list;
  }

  py::dict run(const py::dict& feeds) {
    const auto lock = lock_session();
    for (const auto& [key, value] : feeds) {
      const std::string name = py::cast<std::string>(key);
      const omni::TensorView slot = input_named(name);
      if (!py::isinstance<py::array>(value)) {
        throw py::value_error("input '" + name + "': expected a numpy array (" + describe(slot) + "), got " +
                              std::string(py::str(value.get_type().attr("__name__"))));
      }
      const auto array = py::reinterpret_borrow<py::array>(value);
      const std::vector<py::ssize_t> shape(array.shape(), array.shape() + array.ndim());
      if (!array.dtype().is(numpy_dtype(slot.dtype())) || shape != shape_of(slot)) {
        throw py::value_error("input '" + name + "' is " + describe(slot) + ", got " +
                              std::string(py::str(array.dtype())) + shape_text(shape));
      }
      const auto contiguous = py::array::ensure(array, py::array::c_style);
      std::memcpy(slot.data(), contiguous.data(), slot.bytes());
    }
    {
      py::gil_scoped_release release;
      session_->run();
    }
    py::dict outputs;
    for (std::size_t i = 0; i < session_->num_outputs(); ++i) {
      const omni::TensorView t = session_->output(i);
      py::array copy(numpy_dtype(t.dtype()), shape_of(t));
      std::memcpy(copy.mutable_data(), t.data(), t.bytes());
      outputs[py::str(std::string(t.name()))] = copy;
    }
    return outputs;
  }

  // A writable view onto the input's arena slot, kept alive by (and valid as long as) the
  // session object.
  py::array input_buffer(const std::string& name, const py::object& self) {
    const omni::TensorView slot = input_named(name);
    return py::array(numpy_dtype(slot.dtype()), shape_of(slot), slot.data(), self);
  }

  void set_task(const std::string& name) {
    const auto lock = lock_session();
    session_->set_task(name);
  }

  void set_task_embedding(const py::array& embedding) {
    if (!embedding.dtype().is(py::dtype::of<float>()) || embedding.ndim() != 1) {
      throw py::value_error("set_task_embedding: expected a 1-D float32 array, got " + std::string(py::str(embedding.dtype())) +
                            shape_text({embedding.shape(), embedding.shape() + embedding.ndim()}));
    }
    const auto contiguous = py::array_t<float, py::array::c_style>::ensure(embedding);
    const auto lock = lock_session();
    session_->set_task_embedding({contiguous.data(), static_cast<std::size_t>(contiguous.size())});
  }

  void set_dabn_mode(const std::string& mode) {
    omni::DabnMode m;
    if (mode == "freeze") {
      m = omni::DabnMode::kFreeze;
    } else if (mode == "adapt") {
      m = omni::DabnMode::kAdapt;
    } else {
      throw py::value_error("dabn mode must be 'freeze' or 'adapt', got '" + mode + "'");
    }
    const auto lock = lock_session();
    session_->set_dabn_mode(m);
  }

  std::string dabn_mode() {
    const auto lock = lock_session();
    return session_->dabn_mode() == omni::DabnMode::kAdapt ? "adapt" : "freeze";
  }

  void reset_dabn() {
    const auto lock = lock_session();
    session_->reset_dabn();
  }

  py::dict metadata() const { return metadata_dict(session_->metadata()); }
  std::size_t arena_bytes() const { return session_->arena_bytes(); }

  py::list steps() const {
    py::list list;
    for (const omni::StepInfo& s : session_->steps()) list.append(py::make_tuple(s.node, s.kernel));
    return list;
  }

 private:
  omni::TensorView input_named(const std::string& name) const {
    try {
      return session_->input(name);
    } catch (const omni::Error& e) {
      throw py::value_error(e.what());
    }
  }

  // Waits for the session without the GIL: the thread that holds the lock may be in run(),
  // which takes the GIL back at its end.
  std::unique_lock<std::mutex> lock_session() {
    py::gil_scoped_release release;
    return std::unique_lock(mutex_);
  }

  std::optional<omni::Session> session_;
  std::mutex mutex_;
};

}  // namespace

PYBIND11_MODULE(_omni, m) {
  m.doc() = "The OminiAdapt runtime: load a .omni model file, run it on NumPy arrays.";
  py::register_exception<omni::Error>(m, "Error", PyExc_RuntimeError);

  py::class_<PySession>(m, "Session", R"(A loaded model (omni::Session).

Session(path, threads=1, precision=None, kernels="fastest", max_arena_bytes=0, isa=None)
  precision: None (the default: each layer's from the model file, float32 unless
    omni-convert --precision lowered it), "fp32", "bf16" or "int8": with "bf16", Gemm, MatMul
    and the GEMM convolutions (im2col, 1x1) but the output heads multiply operands rounded to
    bfloat16 and sum in float32; with "int8", the Gemm and im2col/1x1 convolution layers that
    carry a calibrated input_scale (omni-convert --precision int8) multiply int8-quantized
    operands and sum in int32, the others float32; every other op (Winograd convolutions and convolutions of fewer
    than 64 filters included) stays float32.
  kernels: "fastest" (the default) or "reference" (the plain reference kernels).
  max_arena_bytes: the largest arena a model may ask for; 0: half the physical memory.
  isa: the best instruction set the kernels may use ("avx512", "avx2", "neon",
    "reference"); None: the CPU's best (OMNI_ISA caps it too).
Raises omni.Error (a RuntimeError) with the runtime's message for a bad file.)")
      .def(py::init<const std::string&, int, const std::optional<std::string>&, const std::string&, std::size_t,
                    const std::optional<std::string>&>(),
           py::arg("path"), py::arg("threads") = 1, py::arg("precision") = py::none(), py::arg("kernels") = "fastest",
           py::arg("max_arena_bytes") = 0, py::arg("isa") = py::none())
      .def_property_readonly("inputs", [](const PySession& s) { return s.infos(true); },
                             "[TensorInfo(name, dtype, shape)] of the model's inputs")
      .def_property_readonly("outputs", [](const PySession& s) { return s.infos(false); },
                             "[TensorInfo(name, dtype, shape)] of the model's outputs")
      .def("run", &PySession::run, py::arg("feeds") = py::dict(),
           R"(Runs the model once and returns {output name: new numpy array}.

feeds: {input name: array}, each of exactly the input's dtype and shape (else ValueError
naming the input); it is copied into the session. Inputs left out keep what they hold (the
previous feed, what set_task wrote, what was written through input_buffer).)")
      .def(
          "input_buffer", [](py::object self, const std::string& name) { return self.cast<PySession&>().input_buffer(name, self); },
          py::arg("name"),
          "A writable numpy view of the input inside the session (zero-copy feeding): fill it, then run(). "
          "It keeps the session alive.")
      .def("set_task", &PySession::set_task, py::arg("name"), "Selects a trained task (metadata 'task_names').")
      .def("set_task_embedding", &PySession::set_task_embedding, py::arg("embedding"),
           "Routes an unseen task embedding (1-D float32) through every DABN layer.")
      .def("set_dabn_mode", &PySession::set_dabn_mode, py::arg("mode"), "'freeze' (the default) or 'adapt'.")
      .def_property_readonly("dabn_mode", &PySession::dabn_mode)
      .def("reset_dabn", &PySession::reset_dabn, "Every task's DABN statistics back to the model file's.")
      .def_property_readonly("metadata", &PySession::metadata, "The model file's metadata as a dict.")
      .def_property_readonly("arena_bytes", &PySession::arena_bytes)
      .def_property_readonly("steps", &PySession::steps, "[(node, kernel)] in run order.");
}
