/* robot_plant_can.c - navctl-robot-plant-can: the robot plant (C twin) over CAN FD (world_can.c). */
#include "world_can.h"

int main(int argc, char **argv)
{
    return world_can_main(argc, argv, WORLD_ROBOT, "navctl-robot-plant-can");
}
