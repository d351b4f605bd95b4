/* The header bindgen reads to regenerate src/bindings.rs (see README.md). */
#include <interfaces/highs_c_api.h>
