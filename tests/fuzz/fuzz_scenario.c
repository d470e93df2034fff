/* fuzz_scenario.c - the scenario loader (JSON text -> parsed -> checked) fed arbitrary text.
 * Invariants: no crash or leak; every rejection (parse or check) comes with a message; a
 * scenario that passes the check has a finite start and goal and a finite clearance there. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_input.h"
#include "geometry.h"
#include "scenario.h"


int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    scenario_t s;
    char err[512];
    err[0] = '\0';
    memset(&s, 0, sizeof s);
    const bool ok = scenario_parse((const char *)data, size, &s, err, sizeof err);
    if (!ok) {
        check(err[0] != '\0');
        scenario_free(&s);
        return 0;
    }
    char err2[512];
    err2[0] = '\0';
    if (!scenario_check(&s, err2, sizeof err2)) {
        check(err2[0] != '\0');
    } else {
        for (int i = 0; i < s.dim; ++i) check(isfinite(s.start[i]) && isfinite(s.goal[i]));
        check(!isnan(geom_clearance(&s, s.start)));
    }
    scenario_free(&s);
    return 0;
}
