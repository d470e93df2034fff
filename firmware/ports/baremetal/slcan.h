/*
 * slcan.h - CAN frames as SLCAN (Lawicel) ASCII lines, the serial-line framing of USB-CAN
 * adapters and of Linux slcand, with its widely used CAN FD extension:
 *   tIIILDD..\r       classic, 11-bit id (3 hex), L = 0..8, 2L hex data digits
 *   TIIIIIIIILDD..\r  classic, 29-bit id (8 hex)
 *   dIIILDD..\r       CAN FD without bit-rate switch (D: 29-bit id)
 *   bIIILDD..\r       CAN FD with bit-rate switch (B: 29-bit id)
 * In FD lines L is the DLC code 0..9, A..F: 0..8, 12, 16, 20, 24, 32, 48, 64 bytes.
 * Hex digits are written upper case and read in either case. A line ends at '\r' (or '\n').
 * Pure C11: no OS header, no heap; the codec of the PIL link (can_slcan.c) and of its tests.
 */
#ifndef NAVCTL_SLCAN_H
#define NAVCTL_SLCAN_H

#include <stddef.h>
#include <stdint.h>

#include "can_if.h"

/* can_frame_t.flags bit of a CAN FD frame sent with bit-rate switch ('b'/'B' lines). */
#define SLCAN_FLAG_BRS 0x04u

/* The longest line: 'D' + 8 id digits + DLC + 128 data digits (the terminator not counted). */
#define SLCAN_LINE_MAX 138u

/* Codec results (0 = a frame; negative = the line was rejected). */
#define SLCAN_OK 0
#define SLCAN_E_CMD (-1)    /* first character is not t/T/d/D/b/B (remote frames included) */
#define SLCAN_E_HEX (-2)    /* a character where a hex digit belongs is not one */
#define SLCAN_E_LEN (-3)    /* line length does not match its DLC, or DLC invalid for the kind */
#define SLCAN_E_ID (-4)     /* identifier out of range (11-bit > 0x7FF, 29-bit > 0x1FFFFFFF) */
#define SLCAN_E_LONG (-5)   /* more than SLCAN_LINE_MAX characters before the terminator */
#define SLCAN_E_ARG (-6)    /* encode: invalid frame (length, id) or output too small */

/* Encodes f into line[0..] with the terminator '\r' (no NUL); returns the number of characters
 * written, or SLCAN_E_ARG (invalid length for the frame kind, id out of range, cap too small:
 * cap >= SLCAN_LINE_MAX + 1 always suffices). FD frames use 'd'/'D', or 'b'/'B' with
 * SLCAN_FLAG_BRS. */
int slcan_encode(const can_frame_t *f, char *line, size_t cap);

/* Decodes one line (n characters, without its terminator) into *f; SLCAN_OK or a negative
 * SLCAN_E_* code (then *f is unspecified). */
int slcan_decode(const char *line, size_t n, can_frame_t *f);

/* Line assembler for a byte stream. */
typedef struct {
    char buf[SLCAN_LINE_MAX];
    uint32_t n;         /* characters of the current line */
    uint8_t overlong;   /* the current line ran past SLCAN_LINE_MAX: dropped at its end */
    uint8_t done;       /* buf holds a complete line (returned by the last feed) */
} slcan_rx_t;

/* Starts an empty line. */
void slcan_rx_init(slcan_rx_t *rx);

/* Feeds one received byte: 1 when it ended a non-empty line (rx->buf[0..rx->n) holds it until
 * the next call), 0 when more is needed (empty lines are skipped), SLCAN_E_LONG when it ended
 * an overlong line (discarded). */
int slcan_rx_feed(slcan_rx_t *rx, uint8_t c);

/* Feeds one byte and decodes the line it ends: 1 and *f on a frame, 0 when more is needed,
 * a negative SLCAN_E_* code for a rejected line. */
int slcan_rx_frame(slcan_rx_t *rx, uint8_t c, can_frame_t *f);

/* The FD DLC code (0..15) of a length, or -1 when n is not a valid CAN FD length. */
int slcan_fd_dlc(uint32_t n);

#endif
