/*
 * sizes.c - compiled (never linked) at the default capacities so that `nm -S` reports the
 * size of each caller-owned state structure of the core and the loop for the size table.
 */
#include "apf.h"
#include "mfac.h"
#include "mfacf.h"
#include "node.h"
#include "pathmetrics.h"

/* One array per structure: its size is sizeof the structure. */
char navctl_sizeof_node_t[sizeof(node_t)];
char navctl_sizeof_mfac_t[sizeof(mfac_t)];
char navctl_sizeof_mfacf_t[sizeof(mfacf_t)];
char navctl_sizeof_apf_t[sizeof(apf_t)];
char navctl_sizeof_pm_t[sizeof(pm_t)];
char navctl_sizeof_apf_sources[(size_t)APF_SOURCE_CAPACITY * 3u * sizeof(navctl_real_t)];
