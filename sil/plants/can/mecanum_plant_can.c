/* mecanum_plant_can.c - navctl-mecanum-plant-can: the mecanum plant (C twin) over CAN FD (world_can.c). */
#include "world_can.h"

int main(int argc, char **argv)
{
    return world_can_main(argc, argv, WORLD_MECANUM, "navctl-mecanum-plant-can");
}
