/* robot_plant_lcm.c - navctl-robot-plant: the robot plant (C twin) over LCM (world_lcm.c). */
#include "world_lcm.h"

int main(int argc, char **argv)
{
    return world_lcm_main(argc, argv, WORLD_ROBOT, "navctl-robot-plant");
}
