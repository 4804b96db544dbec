/* Compiled as C: the C header must stay valid C. */
#include "omni/omni_c.h"

int omni_c_api_compiles_as_c(void) {
  omni_tensor t;
  t.dtype = OMNI_FLOAT32;
  return t.dtype == OMNI_FLOAT32 && omni_session_num_inputs(NULL) == 0;
}
