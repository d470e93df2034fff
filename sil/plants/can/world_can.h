/* world_can.h - the CAN FD process of the C world plants (world_can.c): robot_plant_can.c and
 * mecanum_plant_can.c are its two programs. */
#ifndef NAVCTL_WORLD_CAN_H
#define NAVCTL_WORLD_CAN_H

#include "lockstep/world_cli.h"

/* The whole process (options, set-up, the loop until STOP / node lost / a signal, the exit
 * line); returns the exit status (0 stopped, 2 bad option, 4 node lost, 5 transport error,
 * 6 mismatch). */
int world_can_main(int argc, char **argv, world_kind_t kind, const char *prog);

#endif /* NAVCTL_WORLD_CAN_H */
