// The C API: a thin shell over omni::Session that turns exceptions into status codes.
#include "omni/omni_c.h"

#include <string>

#include "omni/omni.h"

struct omni_session {
  omni::Session session;
};

struct omni_dabn_snapshot {
  omni::DabnSnapshot snapshot;
};

namespace {

thread_local std::string last_error;

template <typename F>
omni_status guarded(F&& f) {
  try {
    f();
    last_error.clear();
    return OMNI_OK;
  } catch (const std::exception& e) {
    last_error = e.what();
  } catch (...) {
    last_error = "unknown error";
  }
  return OMNI_ERROR;
}

omni_status null_argument(const char* what) {
  last_error = std::string(what) + " must not be NULL";
  return OMNI_INVALID_ARGUMENT;
}

void describe(const omni::TensorView& v, omni_tensor* out) {
  out->name = v.name().data();  // names are stored as std::string: NUL-terminated
  out->dtype = static_cast<omni_dtype>(v.dtype());
  out->rank = v.shape().size();
  out->shape = v.shape().data();
  out->numel = v.numel();
  out->bytes = v.bytes();
  out->data = v.data();
}

}  // namespace

extern "C" {

omni_status omni_session_load(const char* model_path, int threads, omni_session** out) {
  if (!model_path) return null_argument("model_path");
  if (!out) return null_argument("out");
  *out = nullptr;
  return guarded([&] {
    omni::SessionOptions options;
    options.threads = threads;
    *out = new omni_session{omni::Session::load(model_path, options)};
  });
}

void omni_session_free(omni_session* session) { delete session; }

size_t omni_session_num_inputs(const omni_session* session) { return session ? session->session.num_inputs() : 0; }
size_t omni_session_num_outputs(const omni_session* session) { return session ? session->session.num_outputs() : 0; }

omni_status omni_session_input(const omni_session* session, size_t index, omni_tensor* out) {
  if (!session || !out) return null_argument(!session ? "session" : "out");
  return guarded([&] { describe(session->session.input(index), out); });
}
omni_status omni_session_output(const omni_session* session, size_t index, omni_tensor* out) {
  if (!session || !out) return null_argument(!session ? "session" : "out");
  return guarded([&] { describe(session->session.output(index), out); });
}
omni_status omni_session_input_by_name(const omni_session* session, const char* name, omni_tensor* out) {
  if (!session || !name || !out) return null_argument(!session ? "session" : !name ? "name" : "out");
  return guarded([&] { describe(session->session.input(std::string_view(name)), out); });
}
omni_status omni_session_output_by_name(const omni_session* session, const char* name, omni_tensor* out) {
  if (!session || !name || !out) return null_argument(!session ? "session" : !name ? "name" : "out");
  return guarded([&] { describe(session->session.output(std::string_view(name)), out); });
}

omni_status omni_session_run(omni_session* session) {
  if (!session) return null_argument("session");
  return guarded([&] { session->session.run(); });
}

size_t omni_session_arena_bytes(const omni_session* session) { return session ? session->session.arena_bytes() : 0; }

omni_status omni_session_set_task(omni_session* session, const char* name) {
  if (!session || !name) return null_argument(!session ? "session" : "name");
  return guarded([&] { session->session.set_task(name); });
}

omni_status omni_session_set_task_embedding(omni_session* session, const float* embedding, size_t length) {
  if (!session || (!embedding && length)) return null_argument(!session ? "session" : "embedding");
  return guarded([&] { session->session.set_task_embedding(std::span<const float>(embedding, length)); });
}

omni_status omni_session_set_dabn_mode(omni_session* session, omni_dabn_mode mode) {
  if (!session) return null_argument("session");
  return guarded([&] {
    omni::check(mode == OMNI_DABN_FREEZE || mode == OMNI_DABN_ADAPT,
                "the DABN mode must be OMNI_DABN_FREEZE or OMNI_DABN_ADAPT, got " + std::to_string(static_cast<int>(mode)));
    session->session.set_dabn_mode(mode == OMNI_DABN_ADAPT ? omni::DabnMode::kAdapt : omni::DabnMode::kFreeze);
  });
}

omni_status omni_session_reset_dabn(omni_session* session) {
  if (!session) return null_argument("session");
  return guarded([&] { session->session.reset_dabn(); });
}

omni_status omni_session_snapshot_dabn(const omni_session* session, omni_dabn_snapshot** out) {
  if (!session || !out) return null_argument(!session ? "session" : "out");
  *out = nullptr;
  return guarded([&] { *out = new omni_dabn_snapshot{session->session.snapshot_dabn()}; });
}

omni_status omni_session_restore_dabn(omni_session* session, const omni_dabn_snapshot* snapshot) {
  if (!session || !snapshot) return null_argument(!session ? "session" : "snapshot");
  return guarded([&] { session->session.restore_dabn(snapshot->snapshot); });
}

void omni_dabn_snapshot_free(omni_dabn_snapshot* snapshot) { delete snapshot; }

const char* omni_last_error(void) { return last_error.c_str(); }

}  // extern "C"
