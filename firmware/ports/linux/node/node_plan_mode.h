/* node_plan_mode.h - navctl-node's planner mode (`--mode plan`), see node_plan_mode.c. */
#ifndef NAVCTL_NODE_PLAN_MODE_H
#define NAVCTL_NODE_PLAN_MODE_H

/* Runs navctl-node in planner mode with the program's arguments (argv[0] = program name);
 * returns the exit code (NODE_EXIT_*). */
int node_plan_main(int argc, char **argv);

#endif
