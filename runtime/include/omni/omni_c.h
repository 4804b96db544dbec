/* OminiAdapt runtime, C API: for embedding from C and from other languages' FFIs.
 *
 *   omni_session* s = NULL;
 *   if (omni_session_load("policy.omni", 2, &s) != OMNI_OK) {   // 2 threads
 *     fprintf(stderr, "%s\n", omni_last_error());
 *     return 1;
 *   }
 *   omni_session_set_task(s, "pick");         // a name from the metadata's task_names
 *   omni_tensor in;
 *   omni_session_input(s, 0, &in);            // in.data points into the arena
 *   memcpy(in.data, frame, in.bytes);
 *   omni_session_run(s);                      // no heap allocation after the first
 *   omni_tensor out;
 *   omni_session_output_by_name(s, "actions", &out);
 *   use((const float*)out.data, out.numel);   // valid until the next run
 *   omni_session_free(s);
 *
 * Every function returns OMNI_OK or an error code; omni_last_error() describes the last
 * error of the calling thread. No function throws or aborts on bad input.
 */
#ifndef OMNI_OMNI_C_H_
#define OMNI_OMNI_C_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum omni_status {
  OMNI_OK = 0,
  OMNI_ERROR = 1,            /* a rejected model, name, index or argument */
  OMNI_INVALID_ARGUMENT = 2  /* a NULL pointer where one is not allowed */
} omni_status;

/* Same codes as the model file's dtypes. */
typedef enum omni_dtype {
  OMNI_FLOAT32 = 1, OMNI_FLOAT16 = 2, OMNI_BFLOAT16 = 3, OMNI_INT8 = 4, OMNI_UINT8 = 5,
  OMNI_INT32 = 6, OMNI_INT64 = 7, OMNI_BOOL = 8
} omni_dtype;

typedef struct omni_session omni_session;

typedef struct omni_tensor {
  const char* name;
  omni_dtype dtype;
  size_t rank;
  const int64_t* shape;
  size_t numel;
  size_t bytes;
  void* data;
} omni_tensor;

omni_status omni_session_load(const char* model_path, int threads, omni_session** out);
void omni_session_free(omni_session* session);
size_t omni_session_num_inputs(const omni_session* session);
size_t omni_session_num_outputs(const omni_session* session);
omni_status omni_session_input(const omni_session* session, size_t index, omni_tensor* out);
omni_status omni_session_output(const omni_session* session, size_t index, omni_tensor* out);
omni_status omni_session_input_by_name(const omni_session* session, const char* name, omni_tensor* out);
omni_status omni_session_output_by_name(const omni_session* session, const char* name, omni_tensor* out);
omni_status omni_session_run(omni_session* session);
size_t omni_session_arena_bytes(const omni_session* session);

/* Tasks and DABN layers (OmniAdapt), between runs; the semantics of omni::Session's
 * set_task, set_task_embedding, set_dabn_mode, reset_dabn, snapshot_dabn, restore_dabn. */
typedef enum omni_dabn_mode { OMNI_DABN_FREEZE = 0, OMNI_DABN_ADAPT = 1 } omni_dabn_mode;
typedef struct omni_dabn_snapshot omni_dabn_snapshot;

omni_status omni_session_set_task(omni_session* session, const char* name);
omni_status omni_session_set_task_embedding(omni_session* session, const float* embedding, size_t length);
omni_status omni_session_set_dabn_mode(omni_session* session, omni_dabn_mode mode);
omni_status omni_session_reset_dabn(omni_session* session);
/* *out is a new snapshot, freed with omni_dabn_snapshot_free. */
omni_status omni_session_snapshot_dabn(const omni_session* session, omni_dabn_snapshot** out);
omni_status omni_session_restore_dabn(omni_session* session, const omni_dabn_snapshot* snapshot);
void omni_dabn_snapshot_free(omni_dabn_snapshot* snapshot);
/* The last error message of the calling thread ("" if none). */
const char* omni_last_error(void);

#ifdef __cplusplus
}
#endif

#endif /* OMNI_OMNI_C_H_ */
