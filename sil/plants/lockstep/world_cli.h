/*
 * world_cli.h - the command line and the set-up of the C twins of the world plants (the robot
 * plant of the planner SIL, the mecanum plant of the navigation SIL) over LCM and over CAN FD:
 * the same options as their Python twins (sil/plants/robot.py, robot_can.py, mecanum.py,
 * mecanum_can.py), the scenario loaded once (firmware/ports/linux/scenario.h: the heap is used
 * at set-up only), the physics and the lockstep core (plant_server.h) set up over it.
 * Host programs only (stdio, the scenario loader).
 */
#ifndef NAVCTL_WORLD_CLI_H
#define NAVCTL_WORLD_CLI_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "mecanum_plant.h"
#include "plant_server.h"
#include "robot_plant.h"
#include "scenario.h"

typedef enum { WORLD_ROBOT = 0, WORLD_MECANUM = 1 } world_kind_t;

#define WORLD_CLI_SETS_MAX 64u

typedef struct {
    world_kind_t kind;
    bool can;                    /* CAN FD process (--ifname), else LCM (--lcm-url) */
    const char *prog;
    const char *scenario_path;
    const char *sets[WORLD_CLI_SETS_MAX];   /* --set NAME=VALUE, in order */
    size_t n_sets;
    const char *params[WORLD_CLI_SETS_MAX]; /* --param NAME=VALUE (mecanum), in order */
    size_t n_params;
    bool have_radius;
    double sense_radius;
    const char *experiment_id;
    long step_us;                /* robot: --step-us */
    long K, laps;                /* mecanum: --K, --laps */
    const char *url;             /* --lcm-url (NULL: the default) */
    const char *ifname;          /* --ifname */
    const char *can_profile;     /* --can-profile fd|classic (CAN; checked by the CAN process) */
    const char *log_path, *ready_file;
    int64_t timeout_us, start_timeout_us;
} world_cli_t;

/* Parses argv for a plant of kind (LCM or CAN); 0 to run, 1 when --help or --version was
 * printed (exit 0),
 * 2 on a bad option (message on stderr). */
int world_cli_parse(world_cli_t *o, world_kind_t kind, bool can, const char *prog, int argc, char **argv);

/* The world plant of a parsed command line: the scenario, the physics, the server. */
typedef struct {
    world_kind_t kind;
    scenario_t scn;
    robot_plant_t robot;
    mecanum_plant_t mecanum;
    plant_server_t server;
} world_plant_t;

/* Loads the scenario (with the --set overrides, checked as the Python plants check it), sets
 * the physics and the server up with send/tx; false with the message on stderr (exit 2). */
bool world_plant_setup(world_plant_t *w, const world_cli_t *o, const char *who, plant_send_fn send, void *tx);

/* Frees the scenario. */
void world_plant_free(world_plant_t *w);

/* Writes "PROG: exit CODE rx .. tx .. ..." with the server's counters, extra (the transport's,
 * already formatted, may be "") and the physics' counters to stderr. */
void world_plant_exit_line(const world_plant_t *w, const char *who, int code, const char *extra);

#endif /* NAVCTL_WORLD_CLI_H */
