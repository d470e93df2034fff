/* node_nav_mode.h - navctl-node's navigation mode (`--mode navigate`), see node_nav_mode.c. */
#ifndef NAVCTL_NODE_NAV_MODE_H
#define NAVCTL_NODE_NAV_MODE_H

/* Runs navctl-node in navigation mode with the program's arguments (argv[0] = program name);
 * returns the exit code (NODE_EXIT_* or NODE_NAV_EXIT_SAFETY). */
int node_nav_main(int argc, char **argv);

#endif
