/*
 * learned.h - the tracker's learned state (ILC memory) in a file, for navctl-node
 * --save-state / --load-state. A thin wrapper over the core's byte-buffer API
 * (mfac_save_state / mfac_load_state: versioned "NVMF" format with a CRC-32): the file holds
 * exactly those bytes. Writes are atomic (a temporary file in the same folder, fsync, rename).
 * Static buffers only; every failure is reported on stderr prefixed by prog.
 */
#ifndef NAVCTL_LEARNED_H
#define NAVCTL_LEARNED_H

#include <stdbool.h>

#include "mfac.h"

/* Largest learned state this build can hold (K = MFAC_K_CAPACITY), bytes. */
#define LEARNED_MAX_BYTES ((size_t)MFAC_K_CAPACITY * 2u * sizeof(navctl_real_t) + 256u)

/* Reads path and loads it into the configured tracker t (before the run). Returns
 * NAVCTL_OK, or the refusal (NAVCTL_E_CORRUPT, NAVCTL_E_MISMATCH naming what differs,
 * NAVCTL_E_STATE, NAVCTL_E_BUFFER for an unreadable file) with a message; t unchanged then. */
navctl_status_t learned_load_file(const char *prog, mfac_t *t, const char *path);

/* Saves t's learned state (at an iteration boundary) to path atomically. NAVCTL_OK, else
 * the error (NAVCTL_E_STATE: not at a boundary; NAVCTL_E_BUFFER: I/O) with a message. */
navctl_status_t learned_save_file(const char *prog, const mfac_t *t, const char *path);

/* True if path's folder exists and is writable (checked before the run; else a message). */
bool learned_path_writable(const char *prog, const char *path);

#endif /* NAVCTL_LEARNED_H */
