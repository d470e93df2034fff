/* mecanum_plant_lcm.c - navctl-mecanum-plant: the mecanum plant (C twin) over LCM (world_lcm.c). */
#include "world_lcm.h"

int main(int argc, char **argv)
{
    return world_lcm_main(argc, argv, WORLD_MECANUM, "navctl-mecanum-plant");
}
