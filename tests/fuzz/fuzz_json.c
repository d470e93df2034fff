/* fuzz_json.c - the JSON parser fed arbitrary bytes: no crash, no leak, an error message on
 * every rejection. */
#include <stdint.h>
#include <stdlib.h>

#include "json.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char err[256];
    err[0] = '\0';
    json_value_t *v = json_parse((const char *)data, size, err, sizeof err);
    if (v == NULL && err[0] == '\0') abort();
    json_free(v);
    return 0;
}
